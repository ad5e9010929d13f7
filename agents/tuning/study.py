"""Optuna studies that several workers share: storage, heartbeats, an exact trial budget.

* **Storage** (:func:`open_storage`): a SQLite file in the run folder by default
  (nothing to start), any SQLAlchemy URL (``sqlite:///...``, ``postgresql://...``) or
  Optuna's journal file (``journal:<path>``). A second worker is the same command with
  the same ``--study-name`` and ``--storage``; the same command also resumes a study
  (``load_if_exists=True``).
* **Heartbeats**: every running trial's worker records a heartbeat every
  ``heartbeat_interval`` seconds; a trial whose heartbeat is older than
  ``grace_period`` (its worker was killed) is failed by the next worker that looks and
  retried as a new trial with the same parameters (``RetryHeartbeatStaleTrialCallback``).
  On an RDB storage this is Optuna's own mechanism; Optuna's journal storage has none,
  so there :class:`Heartbeat` keeps the beat in a trial system attribute, with the same
  interval, grace period and retry callback.
* **An exact budget** (:func:`run_worker`): ``n_trials`` is the study's total. The
  trials that count are the COMPLETE, PRUNED, RUNNING and WAITING ones, in trial-number
  order (numbers are handed out atomically by the storage). A worker asks only for
  what is left, and a trial beyond the first ``n_trials`` (two workers asked at the
  same moment) is given back at once as FAIL with the user attribute
  ``over_budget``, before anything is evaluated. So the workers together finish exactly
  ``n_trials`` (Optuna's ``MaxTrialsCallback`` checks after a trial ends and can
  overshoot by one per worker). At the end a worker waits for the other workers'
  running trials (or their heartbeat timeout and retry) before it returns.
* **Seeded**: each trial is sampled by a TPE sampler (constant liar) seeded from
  ``seed`` and the trial's number, so one worker reproduces a study exactly and
  parallel workers never repeat each other's samples. (The sampler is univariate:
  Optuna's multivariate TPE samples inside ``ask``, before the trial's number could
  seed it.)
* **Batches**: a worker asks ``batch`` trials at once (the sampler's constant liar
  keeps them apart) and evaluates them together: many gain trials share one batched
  simulation.
"""

from __future__ import annotations

import contextlib
import inspect
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna
from optuna.exceptions import ExperimentalWarning, UpdateFinishedTrialError
from optuna.trial import Trial, TrialState

from .presets import plain_data

__all__ = [
    "COUNTED_STATES",
    "HEARTBEAT_ATTR",
    "Heartbeat",
    "StudyConfigMismatch",
    "StudyOptions",
    "make_sampler",
    "open_storage",
    "open_study",
    "run_worker",
]

#: Trial states that use up the budget.
COUNTED_STATES = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING, TrialState.WAITING)
#: System attribute holding a trial's last heartbeat (journal storage; Unix time).
HEARTBEAT_ATTR = "crane_tune:heartbeat"
#: System attribute set after a trial's first native heartbeat: Optuna's RDB storage
#: never fails a running trial that has no heartbeat (its worker died between creating
#: it and its first beat), so such a trial is failed by its start time instead.
BEATEN_ATTR = "crane_tune:beaten"
#: User attribute of a trial given back because the budget was full.
OVER_BUDGET_ATTR = "over_budget"
#: Study user attribute recording what the study measures (checked on resume).
CONFIG_ATTR = "crane_tune:config"
DEFAULT_MAX_RETRY = 3

try:  # Optuna >= 4.9 names it for what it does
    from optuna.storages import RetryHeartbeatStaleTrialCallback as _RetryCallback
except ImportError:  # pragma: no cover - older Optuna
    from optuna.storages import RetryFailedTrialCallback as _RetryCallback


class StudyConfigMismatch(ValueError):
    """The stored study measures something else than this command."""


@contextlib.contextmanager
def _quiet_experimental():
    """Heartbeats, the journal and the constant liar are experimental in Optuna: no
    warning; nor Optuna's note that heartbeats are meant for ``Study.optimize`` (this
    module beats for its asked trials itself)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)
        warnings.filterwarnings("ignore", message="Heartbeat of storage is supposed")
        yield


def open_storage(
    spec: str | None,
    default_path: Path,
    *,
    heartbeat_interval: int | None = 60,
    grace_period: int | None = None,
    max_retry: int | None = DEFAULT_MAX_RETRY,
):
    """``(storage, heartbeat)`` of ``spec``: ``None`` (a SQLite file at ``default_path``),
    a SQLAlchemy URL, or ``journal:<path>``. ``heartbeat_interval`` ``None`` or 0
    disables heartbeats; ``grace_period`` defaults to twice the interval."""
    if heartbeat_interval is not None and heartbeat_interval < 0:
        raise ValueError(f"--heartbeat-interval must be >= 0, got {heartbeat_interval}")
    interval = heartbeat_interval or None
    if grace_period is not None and grace_period <= 0:
        raise ValueError(f"--grace-period must be > 0, got {grace_period}")
    grace = None if interval is None else (grace_period or 2 * interval)
    if interval is not None and grace <= interval:
        raise ValueError(
            f"--grace-period ({grace}) must exceed --heartbeat-interval ({interval}), or a "
            "live worker's trial could be failed between two beats"
        )
    with _quiet_experimental():
        retry = _RetryCallback(max_retry=max_retry)
    if spec is None:
        default_path.parent.mkdir(parents=True, exist_ok=True)
        spec = f"sqlite:///{default_path}"
    if spec.startswith("journal:"):
        path = Path(spec[len("journal:") :])
        if not path.name:
            raise ValueError("--storage journal:<path> needs a file path")
        path.parent.mkdir(parents=True, exist_ok=True)
        backend = optuna.storages.journal.JournalFileBackend(str(path))
        storage = optuna.storages.JournalStorage(backend)
        return storage, Heartbeat(storage, interval, grace, retry, native=False)
    if "://" not in spec:
        raise ValueError(
            f"--storage must be a SQLAlchemy URL (sqlite:///file.db, postgresql://...) or "
            f"journal:<path>, got {spec!r}"
        )
    engine_kwargs = {"connect_args": {"timeout": 60}} if spec.startswith("sqlite") else None
    callback_arg = (
        "heartbeat_stale_trial_callback"
        if "heartbeat_stale_trial_callback"
        in inspect.signature(optuna.storages.RDBStorage).parameters
        else "failed_trial_callback"
    )
    kwargs = {
        "engine_kwargs": engine_kwargs,
        "heartbeat_interval": interval,
        "grace_period": grace,
        callback_arg: retry if interval is not None else None,
    }
    storage = _rdb_storage(spec, kwargs)
    return storage, Heartbeat(storage, interval, grace, retry, native=True)


def _rdb_storage(url: str, kwargs: dict, attempts: int = 5):
    """``RDBStorage(url)``; workers starting together on a new database race to create
    its tables and to stamp its schema version, and the loser sees "already exists" or a
    unique-constraint error: it tries again (the tables are there by then)."""
    from sqlalchemy.exc import IntegrityError, OperationalError

    for attempt in range(attempts):
        try:
            with _quiet_experimental():
                return optuna.storages.RDBStorage(url, **kwargs)
        except (IntegrityError, OperationalError) as exc:
            racing = isinstance(exc, IntegrityError) or "already exists" in str(exc)
            if not racing or attempt == attempts - 1:
                raise
            time.sleep(0.2 * (attempt + 1))
    raise AssertionError("unreachable")


def make_sampler(seed: int, salt: int = 0) -> optuna.samplers.TPESampler:
    """A TPE sampler seeded from ``(seed, salt)``, with the constant liar (so trials
    running at the same time are kept apart)."""
    with _quiet_experimental():
        return optuna.samplers.TPESampler(
            seed=(int(seed) * 1_000_003 + int(salt)) % 2**32, constant_liar=True
        )


def open_study(name: str, storage, direction: str, config: dict[str, Any], seed: int, pruner=None):
    """``(study, created)``: the study ``name``, created here or loaded. ``config`` (what
    the study measures) is stored on creation and must match on resume
    (:class:`StudyConfigMismatch` otherwise). Creation is atomic in the storage, so of
    workers starting together exactly one sees ``created``."""
    sampler = make_sampler(seed)
    try:
        study = optuna.create_study(
            study_name=name, storage=storage, direction=direction, sampler=sampler, pruner=pruner
        )
        created = True
    except optuna.exceptions.DuplicatedStudyError:
        study = optuna.load_study(study_name=name, storage=storage, sampler=sampler, pruner=pruner)
        created = False
    if study.direction != optuna.study.StudyDirection[direction.upper()]:
        raise StudyConfigMismatch(
            f"study {name!r} exists and {study.direction.name.lower()}s; this command "
            f"would {direction} (choose another --study-name)"
        )
    config = plain_data(config)
    stored = study.user_attrs.get(CONFIG_ATTR)
    if stored is None:
        study.set_user_attr(CONFIG_ATTR, config)
    elif stored != config:
        diff = sorted(k for k in set(stored) | set(config) if stored.get(k) != config.get(k))
        raise StudyConfigMismatch(
            f"study {name!r} exists with other settings ({', '.join(diff)} differ: stored "
            f"{ {k: stored.get(k) for k in diff} }, asked { {k: config.get(k) for k in diff} }); "
            "use the same settings to resume it, or another --study-name"
        )
    return study, created


@dataclass(frozen=True)
class StudyOptions:
    """How a study is stored and run (the ``study`` flags of ``python -m agents.tune``)."""

    n_trials: int = 50
    batch: int = 1
    seed: int = 0
    storage: str | None = None  # None: sqlite:///<out>/<name>/study.db
    out: Path = Path("runs") / "tune"
    heartbeat_interval: int | None = 60
    grace_period: int | None = None
    max_retry: int | None = DEFAULT_MAX_RETRY
    progress: bool = True
    plots: bool = True

    def open(self, name: str, direction: str, config: dict[str, Any], pruner=None):
        """``(study, heartbeat, run_dir, created)`` of the study ``name``."""
        if not name or "/" in name or name.startswith("."):
            raise ValueError(f"--study-name must be a plain name (no '/'), got {name!r}")
        run_dir = Path(self.out) / name
        storage, heartbeat = open_storage(
            self.storage,
            run_dir / "study.db",
            heartbeat_interval=self.heartbeat_interval,
            grace_period=self.grace_period,
            max_retry=self.max_retry,
        )
        study, created = open_study(name, storage, direction, config, self.seed, pruner)
        run_dir.mkdir(parents=True, exist_ok=True)
        return study, heartbeat, run_dir, created

    def run(self, study, heartbeat, suggest, evaluate) -> int:
        """:func:`run_worker` with these options."""
        return run_worker(
            study,
            heartbeat,
            n_trials=self.n_trials,
            suggest=suggest,
            evaluate=evaluate,
            batch=self.batch,
            seed=self.seed,
            progress=self.progress,
        )


class Heartbeat:
    """Heartbeats of the trials a worker runs, and failing other workers' stale trials."""

    def __init__(self, storage, interval, grace, retry, native: bool):
        self.storage = storage
        self.interval, self.grace, self.retry = interval, grace, retry
        # native: the storage keeps the beats itself (Optuna's RDB heartbeat)
        self.native = native
        self._beaten: set[int] = set()

    @property
    def enabled(self) -> bool:
        return self.interval is not None

    def beat(self, trial_id: int) -> None:
        if not self.enabled:
            return
        if self.native:
            self.storage.record_heartbeat(trial_id)
            if trial_id not in self._beaten:  # after the beat: marked means it has one
                self.storage.set_trial_system_attr(trial_id, BEATEN_ATTR, True)
                self._beaten.add(trial_id)
        else:
            self.storage.set_trial_system_attr(trial_id, HEARTBEAT_ATTR, time.time())

    @contextlib.contextmanager
    def keep_alive(self, trial_ids: Sequence[int]):
        """Beat for ``trial_ids`` every interval while the block runs."""
        if not self.enabled or not trial_ids:
            yield
            return
        stop = threading.Event()

        def loop() -> None:
            while True:
                for trial_id in trial_ids:
                    with contextlib.suppress(UpdateFinishedTrialError, KeyError):
                        self.beat(trial_id)
                if stop.wait(self.interval):
                    return

        thread = threading.Thread(target=loop, name="crane-tune-heartbeat", daemon=True)
        thread.start()
        try:
            yield
        finally:
            stop.set()
            thread.join()

    def fail_stale(self, study) -> list[int]:
        """Fail the running trials whose heartbeat timed out (and retry them); returns
        the numbers of the trials this call failed (on the native path, only those that
        never beat: Optuna fails and reports the others itself)."""
        if not self.enabled:
            return []
        if self.native:
            with _quiet_experimental():
                optuna.storages.fail_stale_trials(study)
            return self._fail_older_than_grace(study, lambda t: None)
        return self._fail_older_than_grace(study, lambda t: t.system_attrs.get(HEARTBEAT_ATTR))

    def _fail_older_than_grace(self, study, last_beat) -> list[int]:
        """Fail and retry the running trials whose ``last_beat(trial)`` (else, with no
        beat, their start) is older than the grace period."""
        failed = []
        now = time.time()
        for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            if self.native and trial.system_attrs.get(BEATEN_ATTR):
                continue  # it has a native heartbeat: Optuna's to judge
            last = last_beat(trial)
            if last is None:
                last = trial.datetime_start.timestamp() if trial.datetime_start else now
            if now - float(last) <= self.grace:
                continue
            try:
                done = self.storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)
            except UpdateFinishedTrialError:
                continue  # another worker failed it first
            if done:
                failed.append(trial.number)
                with _quiet_experimental():
                    self.retry(study, self.storage.get_trial(trial._trial_id))
        return failed


def _counted(study) -> list:
    """The budget-counting trials, in trial-number order."""
    trials = study.get_trials(deepcopy=False, states=COUNTED_STATES)
    return sorted(trials, key=lambda t: t.number)


def _finished(study) -> int:
    states = (TrialState.COMPLETE, TrialState.PRUNED)
    return len(study.get_trials(deepcopy=False, states=states))


#: ``evaluate(trials, payloads) -> values``: one float per trial, or an
#: ``optuna.TrialPruned`` instance for a pruned one.
Evaluate = Callable[[Sequence[Trial], Sequence[Any]], Sequence[Any]]


def _ask_batch(study, k: int, n_trials: int, suggest, seed: int, heartbeat):
    """Ask ``k`` trials; give back (FAIL, ``over_budget``) those beyond the budget.

    Each trial's parameters are sampled by a sampler seeded from ``seed`` and the trial's
    number (unique in the study): one worker repeats a study exactly, and workers never
    share a seed."""
    asked = []
    for _ in range(k):
        with _quiet_experimental():
            trial = study.ask()
        heartbeat.beat(trial._trial_id)  # at once: a trial is never without a beat
        study.sampler = make_sampler(seed, salt=trial.number)
        asked.append((trial, suggest(trial)))
    in_budget = {t.number for t in _counted(study)[:n_trials]}
    kept = []
    for trial, payload in asked:
        if trial.number in in_budget:
            kept.append((trial, payload))
        else:
            trial.set_user_attr(OVER_BUDGET_ATTR, True)
            _fail(study, trial)
    return kept


def _fail(study, trial) -> None:
    """Fail a trial this worker asked, unless it was finished meanwhile."""
    _tell(study, trial, TrialState.FAIL)


def _tell(study, trial, value) -> bool:
    """Tell one outcome; False if the trial was finished meanwhile: failed when its
    heartbeat timed out, or told by another worker that took the same retried trial
    (SQLite cannot lock the row Optuna pops a waiting trial from)."""
    try:
        if value is TrialState.FAIL:
            study.tell(trial, state=TrialState.FAIL)
        elif isinstance(value, optuna.TrialPruned):
            study.tell(trial, state=TrialState.PRUNED)
        else:
            study.tell(trial, float(value))
    except UpdateFinishedTrialError:
        return False
    except ValueError as exc:
        if "Cannot tell a" not in str(exc):
            raise
        return False
    return True


def run_worker(
    study,
    heartbeat: Heartbeat,
    *,
    n_trials: int,
    suggest: Callable[[Trial], Any],
    evaluate: Evaluate,
    batch: int = 1,
    seed: int = 0,
    progress: bool = True,
    poll: float | None = None,
) -> int:
    """Run trials of ``study`` until it holds ``n_trials`` finished ones; returns how many
    this worker finished. ``suggest(trial)`` samples a trial's parameters; an exception
    in ``evaluate`` fails its trials and is raised (as ``study.optimize`` does)."""
    if n_trials < 1:
        raise ValueError(f"--n-trials must be >= 1, got {n_trials}")
    if batch < 1:
        raise ValueError(f"--batch must be >= 1, got {batch}")
    poll = poll if poll is not None else (heartbeat.interval or 1.0)
    bar = _progress_bar(study, n_trials) if progress else None
    done_here = 0
    try:
        while True:
            heartbeat.fail_stale(study)
            counted = _counted(study)
            waiting = [t for t in counted[:n_trials] if t.state == TrialState.WAITING]
            k = min(batch, max(n_trials - len(counted), 0) + len(waiting))
            if k == 0:
                running = [t for t in counted[:n_trials] if t.state == TrialState.RUNNING]
                if running and heartbeat.enabled:
                    time.sleep(poll)  # another worker's trial: wait for it, or for its timeout
                    continue
                break
            kept = _ask_batch(study, k, n_trials, suggest, seed, heartbeat)
            if not kept:
                continue
            trials = [t for t, _ in kept]
            with heartbeat.keep_alive([t._trial_id for t in trials]):
                try:
                    values = evaluate(trials, [p for _, p in kept])
                except BaseException:
                    for trial in trials:
                        _fail(study, trial)
                    raise
            done_here += sum(_tell(study, t, v) for t, v in zip(trials, values))
            if bar is not None:
                _update_bar(bar, study)
    finally:
        if bar is not None:
            bar.close()
    return done_here


def _progress_bar(study, n_trials: int):
    from tqdm.auto import tqdm

    return tqdm(total=n_trials, initial=_finished(study), desc=study.study_name, unit="trial")


def _update_bar(bar, study) -> None:
    bar.n = min(_finished(study), bar.total)
    with contextlib.suppress(ValueError):
        bar.set_postfix(best=f"{study.best_value:.4g}", refresh=False)
    bar.refresh()
