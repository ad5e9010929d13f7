"""Side by side: the headline rates of a git revision and of the working tree in one run.

``python -m benchmarks.throughput --against REV`` checks ``REV`` out into a temporary
``git worktree`` (removed afterwards), starts one child process per side running this
working tree's ``headline.py`` with ``PYTHONPATH`` (and the working directory) set to
that side's tree, and times the :data:`~benchmarks.throughput.headline.HEADLINES` of
both in interleaved rounds (the side that goes first alternates), keeping each side's
best round. The child uses only public APIs, so ``REV`` may predate this package."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from .headline import HEADLINES, PREFIX

REPO = Path(__file__).resolve().parents[2]
CHILD = Path(__file__).with_name("headline.py")
#: Runs the child as ``__main__`` without putting its folder on ``sys.path`` (its
#: sibling modules must not shadow anything); ``''`` (the side's tree) comes first.
_RUN_CHILD = "import runpy, sys; runpy.run_path(sys.argv[1], run_name='__main__')"


@dataclass(frozen=True)
class Revision:
    """One side: the tree it runs from and how the report names it."""

    label: str
    commit: str  # full hash (the working tree: its HEAD)
    subject: str
    tree: Path
    dirty: bool = False  # the working tree has uncommitted changes


@dataclass
class Comparison:
    before: Revision
    after: Revision
    rounds: int
    block_seconds: float
    rates: dict[str, dict[str, float]] = field(default_factory=dict)  # side -> headline -> best


def git(*args: str, cwd: Path = REPO) -> str:
    done = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"git {' '.join(args)} failed: {done.stderr.strip()}")
    return done.stdout.strip()


def resolve(rev: str) -> Revision:
    """``rev`` as a commit of this repository; ValueError naming ``--against`` if not one."""
    try:
        commit = git("rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}")
    except RuntimeError:
        commit = ""
    if not commit:
        raise ValueError(f"--against: {rev!r} is not a commit of {REPO}")
    subject = git("log", "-1", "--format=%s", commit)
    return Revision(rev, commit, subject, Path())


def working_tree() -> Revision:
    head = git("rev-parse", "HEAD")
    dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    return Revision("working tree", head, git("log", "-1", "--format=%s", head), REPO, dirty)


@contextmanager
def checked_out(revision: Revision) -> Iterator[Revision]:
    """``revision`` in a temporary git worktree, removed (with its folder) on exit."""
    folder = Path(tempfile.mkdtemp(prefix="crane-against-"))
    tree = folder / "tree"
    git("worktree", "add", "--detach", str(tree), revision.commit)
    try:
        yield Revision(revision.label, revision.commit, revision.subject, tree)
    finally:
        git("worktree", "remove", "--force", str(tree))
        shutil.rmtree(folder, ignore_errors=True)


class Child:
    """The headline child of one side, driven line by line over its stdin/stdout."""

    def __init__(self, revision: Revision, log: Path):
        self.revision = revision
        self.log = log
        env = {**os.environ, "PYTHONPATH": str(revision.tree)}
        cmd = [sys.executable, "-c", _RUN_CHILD, str(CHILD)]
        with open(log, "w") as stderr:
            self.process = subprocess.Popen(
                cmd, cwd=revision.tree, env=env, text=True,
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=stderr,
            )  # fmt: skip
        ready = self._read()
        imported = Path(ready["crane_gym"]).resolve()
        if not imported.is_relative_to(revision.tree.resolve()):
            self.close()
            raise RuntimeError(
                f"{revision.label}: the child imported crane_gym from {imported}, "
                f"not from {revision.tree}"
            )

    def _read(self) -> dict:
        for line in iter(self.process.stdout.readline, ""):
            if line.startswith(PREFIX):
                return json.loads(line[len(PREFIX) :])
        self.process.wait()
        tail = self.log.read_text()[-2000:]
        raise RuntimeError(
            f"{self.revision.label} ({self.revision.commit[:10]}): the headline child "
            f"stopped (exit code {self.process.returncode}):\n{tail}"
        )

    def measure(self, seconds: float) -> dict[str, float]:
        self.process.stdin.write(json.dumps({"seconds": seconds}) + "\n")
        self.process.stdin.flush()
        return self._read()

    def close(self) -> None:
        if self.process.poll() is None:
            try:
                self.process.stdin.write(json.dumps({"quit": True}) + "\n")
                self.process.stdin.close()
                self.process.wait(timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                self.process.kill()
                self.process.wait()


def interleave(children: list[Child], rounds: int, seconds: float) -> list[dict[str, float]]:
    """Each side's best rate per headline over ``rounds`` rounds; the side that goes
    first alternates, so a trend in the machine's load favours neither."""
    best = [dict.fromkeys(HEADLINES, 0.0) for _ in children]
    for r in tqdm(range(rounds), desc="side-by-side rounds", unit="round"):
        order = range(len(children)) if r % 2 == 0 else reversed(range(len(children)))
        for i in order:
            for name, rate in children[i].measure(seconds).items():
                best[i][name] = max(best[i][name], rate)
    return best


def compare(rev: str, rounds: int, block_seconds: float) -> Comparison:
    """Time the headlines of ``rev`` (checked out) and of the working tree."""
    before, after = resolve(rev), working_tree()
    with checked_out(before) as tree, tempfile.TemporaryDirectory() as logs:
        children = []
        try:
            for side, name in ((tree, "before"), (after, "after")):
                children.append(Child(side, Path(logs) / f"{name}.log"))
            best = interleave(children, rounds, block_seconds)
        finally:
            for child in children:
                child.close()
    return Comparison(before, after, rounds, block_seconds, dict(zip(("before", "after"), best)))
