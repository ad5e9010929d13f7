"""Training-time env wrappers (usable as rl-zoo3 ``env_wrapper`` entries)."""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from crane_gym.vector.dp_crane import instance_seeds

from .scenarios import get_scenario, start_only

__all__ = [
    "VECTOR_WRAPPERS",
    "ActionPenalty",
    "ActionPenaltyVector",
    "ForceBudget",
    "ForceBudgetVector",
    "RandomizedStart",
    "RandomizedStartVector",
]

_WRAPPER_STREAM = 0x7A11


class _StartMixture:
    """The scenario mixture both wrappers draw from."""

    def __init__(
        self,
        scenarios: Sequence[str],
        weights: Sequence[float] | None,
        owner: str,
        targets: Sequence[float] | None = None,
    ):
        if len(scenarios) == 0:
            raise ValueError(f"{owner}.scenarios must name at least one scenario")
        self.scenarios = [get_scenario(name) for name in scenarios]
        others = [sc.name for sc in self.scenarios if not start_only(sc)]
        if others:
            raise ValueError(
                f"{owner}.scenarios {others} change more than the start; "
                "pass scenario=... to the env instead"
            )
        w = np.ones(len(self.scenarios)) if weights is None else np.asarray(weights, float)
        if w.shape != (len(self.scenarios),) or np.any(w < 0) or not w.sum() > 0:
            raise ValueError(
                f"{owner}.weights must be {len(self.scenarios)} non-negative numbers "
                f"with a positive sum, got {weights!r}"
            )
        self.weights = w / w.sum()
        self.targets = _check_targets(owner, targets)
        self.rng = np.random.default_rng()

    def reseed(self, seeds) -> None:
        self.rng = np.random.default_rng([_WRAPPER_STREAM, *(int(s) for s in seeds)])

    def draw(self) -> dict:
        scenario = self.scenarios[self.rng.choice(len(self.scenarios), p=self.weights)]
        state = scenario.draw_initial_state(self.rng)
        target = scenario.target if self.targets is None else self.rng.uniform(*self.targets)
        return {"initial_state": state.tolist(), "target": float(target)}


def _check_targets(owner: str, targets) -> tuple[float, float] | None:
    if targets is None:
        return None
    try:
        low, high = (float(t) for t in targets)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{owner}.targets must be a (low, high) pair, got {targets!r}") from exc
    if not (np.isfinite(low) and np.isfinite(high) and low <= high):
        raise ValueError(f"{owner}.targets must be finite with low <= high, got {targets!r}")
    return low, high


class RandomizedStart(gym.Wrapper):
    """Start each episode from a scenario drawn from a mixture (training curriculum).

    On every ``reset`` without an explicit ``options["initial_state"]`` it picks one of
    ``scenarios`` (with ``weights``) and starts from that scenario's state for a seed
    drawn from the wrapper's own generator. That generator is reseeded by
    ``reset(seed=...)``, so seeded resets are reproducible. The target is the
    scenario's, or with ``targets=(low, high)`` drawn uniformly from that range.
    The env's own scenario still sets everything else (e.g. ``scenario="mismatch"``
    draws a plant per episode under the wrapper's starts).
    """

    def __init__(
        self,
        env: gym.Env,
        scenarios: Sequence[str] = ("paper-zero", "paper-nonzero", "random-ic"),
        weights: Sequence[float] | None = None,
        targets: Sequence[float] | None = None,
    ):
        super().__init__(env)
        self.mixture = _StartMixture(scenarios, weights, "RandomizedStart", targets)
        self.scenarios, self.weights = self.mixture.scenarios, self.mixture.weights

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.mixture.reseed([seed])
        options = dict(options or {})
        if "initial_state" not in options:
            options = {**self.mixture.draw(), **options}
        return self.env.reset(seed=seed, options=options)


class RandomizedStartVector(gym.vector.VectorWrapper):
    """:class:`RandomizedStart` for a native crane vector env.

    Every reset (the adapter's autoresets pass ``options={"reset_mask": ...}``) draws a
    start for each instance being reset and passes them as ``options["initial_state"]``
    (``(N, 6)``) and ``options["target"]`` (``(N,)``). Each instance draws from its own
    generator, reseeded by its own seed, so instance ``i`` seeded with ``s`` starts
    where :class:`RandomizedStart` seeded with ``s`` does, episode after episode.
    """

    def __init__(
        self,
        env: gym.vector.VectorEnv,
        scenarios: Sequence[str] = ("paper-zero", "paper-nonzero", "random-ic"),
        weights: Sequence[float] | None = None,
        targets: Sequence[float] | None = None,
    ):
        super().__init__(env)
        self.mixtures = [
            _StartMixture(scenarios, weights, "RandomizedStartVector", targets)
            for _ in range(env.num_envs)
        ]

    def reset(self, *, seed=None, options=None):
        n = self.num_envs
        options = dict(options or {})
        mask = np.asarray(options.get("reset_mask", np.ones(n, dtype=bool)), dtype=bool)
        for i, s in enumerate(instance_seeds(seed, n)):
            if s is not None and mask[i]:  # as the env: a seed reseeds only a reset instance
                self.mixtures[i].reseed([s])
        if "initial_state" not in options:
            states = np.zeros((n, 6))
            targets = np.full(n, self.mixtures[0].scenarios[0].target)  # unmasked: ignored
            for i in np.flatnonzero(mask):
                drawn = self.mixtures[i].draw()
                states[i], targets[i] = drawn["initial_state"], drawn["target"]
            options.update(initial_state=states, target=targets)
        return self.env.reset(seed=seed, options=options)


def _budget_penalty(force, budget: float, weight: float, scale: float):
    excess = np.maximum(np.abs(np.asarray(force, dtype=np.float64)) - budget, 0.0)
    return weight * (excess / scale) ** 2


def _check_budget(owner: str, budget, weight, scale) -> tuple[float, float, float]:
    values = {"budget": budget, "weight": weight, "scale": scale}
    for name, value in values.items():
        if not (np.isfinite(value) and value >= 0.0) or (name != "weight" and value == 0.0):
            raise ValueError(f"{owner}.{name} must be finite and > 0 (weight >= 0), got {value!r}")
    return float(budget), float(weight), float(scale)


def _check_relative(owner: str, relative):
    if relative is None:
        return None
    if not (np.isfinite(relative) and relative > 0.0):
        raise ValueError(f"{owner}.relative must be finite and > 0 or None, got {relative!r}")
    return float(relative)


def _baseline_column(obs_size: int) -> int | None:
    """Index of the controller's baseline-force column in a controller-loop observation."""
    from crane_gym.envs.features import INTERNAL_NAMES
    from crane_gym.episodes import OBSERVATION_NAMES

    col = len(OBSERVATION_NAMES) + INTERNAL_NAMES.index("baseline_force_fraction")
    return col if obs_size > col else None


def _step_peak(first_baseline, residual, last_force):
    """Largest |force| of a step: its first substep (the controller's force at the
    step's start plus the new residual, before the controller reacts to it) or its last."""
    first = np.asarray(first_baseline, dtype=np.float64) + np.asarray(residual, dtype=np.float64)
    return np.maximum(np.abs(first), np.abs(np.asarray(last_force, dtype=np.float64)))


class ForceBudget(gym.Wrapper):
    """Reward shaping against force peaks: subtract
    ``weight * ((F_peak - budget)+ / scale)^2``.

    ``F_peak`` is the larger of the step's first and last applied force. The first is
    the controller's force at the step's start (the observation's baseline-force
    column, times ``scale``) plus the new residual; that is where a residual step
    shows before the controller rejects it. The last is ``info["force"]``.
    ``scale`` is the force limit [N] (the observation's force scale).
    With ``relative`` set, each episode's budget is
    ``max(budget, relative * |F_start|)`` with ``F_start`` the controller's force at
    the episode's start, which is where NSSTC's own peak usually is: the agent may then
    use what the controller itself would, and no more.
    ``info["force_budget_penalty"]`` has the term.

    Without it, a residual agent learns to push hard at the start and at the step
    boundaries, on top of the controller's force; the task asks for no larger peak.
    """

    def __init__(
        self,
        env: gym.Env,
        budget: float = 90.0,
        weight: float = 50.0,
        scale: float = 250.0,
        relative: float | None = None,
    ):
        super().__init__(env)
        self.budget, self.weight, self.scale = _check_budget("ForceBudget", budget, weight, scale)
        self.relative = _check_relative("ForceBudget", relative)
        self._column = _baseline_column(env.observation_space.shape[0])
        self._next_baseline = 0.0
        self.episode_budget = self.budget

    def _remember(self, obs) -> None:
        if self._column is not None:
            self._next_baseline = float(obs[self._column]) * self.scale

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._remember(obs)
        self.episode_budget = self.budget
        if self.relative is not None:
            self.episode_budget = max(self.budget, self.relative * abs(self._next_baseline))
        return obs, info

    def step(self, action):
        first_baseline = self._next_baseline
        obs, reward, terminated, truncated, info = self.env.step(action)
        residual = info.get("controller", {}).get("residual_force", 0.0)
        if self._column is None:  # no controller in the loop: the force is held
            first_baseline, residual = info["force"], 0.0
        peak = _step_peak(first_baseline, residual, info["force"])
        penalty = float(_budget_penalty(peak, self.episode_budget, self.weight, self.scale))
        info["force_budget_penalty"] = penalty
        self._remember(obs)
        return obs, reward - penalty, terminated, truncated, info


class ForceBudgetVector(gym.vector.VectorWrapper):
    """:class:`ForceBudget` for a native crane vector env (same penalty, row by row)."""

    def __init__(self, env, budget=90.0, weight=50.0, scale=250.0, relative=None):
        super().__init__(env)
        self.budget, self.weight, self.scale = _check_budget(
            "ForceBudgetVector", budget, weight, scale
        )
        self.relative = _check_relative("ForceBudgetVector", relative)
        self._column = _baseline_column(env.single_observation_space.shape[0])
        self._next_baseline = np.zeros(env.num_envs)
        self.episode_budget = np.full(env.num_envs, self.budget)

    def _remember(self, obs) -> None:
        if self._column is not None:
            self._next_baseline = np.asarray(obs, dtype=np.float64)[:, self._column] * self.scale

    def reset(self, **kwargs):
        obs, infos = self.env.reset(**kwargs)
        self._remember(obs)
        options = kwargs.get("options") or {}
        mask = np.asarray(options.get("reset_mask", np.ones(self.num_envs, dtype=bool)))
        fresh = np.full(self.num_envs, self.budget)
        if self.relative is not None:
            fresh = np.maximum(self.budget, self.relative * np.abs(self._next_baseline))
        self.episode_budget = np.where(mask, fresh, self.episode_budget)
        return obs, infos

    def step(self, actions):
        first_baseline = self._next_baseline
        obs, rewards, terminated, truncated, infos = self.env.step(actions)
        residual = infos.get("controller", {}).get("residual_force", 0.0)
        if self._column is None:
            first_baseline, residual = infos["force"], 0.0
        peak = _step_peak(first_baseline, residual, infos["force"])
        penalty = _budget_penalty(peak, self.episode_budget, self.weight, self.scale)
        self._remember(obs)
        return obs, np.asarray(rewards, dtype=np.float64) - penalty, terminated, truncated, infos


def _check_weight(owner: str, weight) -> float:
    try:
        value = float(weight)
    except (TypeError, ValueError):
        value = float("nan")
    if not (np.isfinite(value) and value >= 0.0):
        raise ValueError(f"{owner}.weight must be finite and >= 0, got {weight!r}")
    return value


def _action_penalty(actions, weight: float, rows: int) -> np.ndarray:
    """``(rows,)``: ``weight`` times the mean square of each row of the (clipped)
    actions (a vector env of size-1 actions may take them as ``(rows,)``)."""
    a = np.clip(np.asarray(actions, dtype=np.float64).reshape(rows, -1), -1.0, 1.0)
    return weight * np.mean(a**2, axis=1)


class ActionPenalty(gym.Wrapper):
    """Reward shaping toward the zero action: subtract ``weight * mean(a^2)`` per step,
    ``a`` the normalised action (clipped to [-1, 1], as the env applies it).

    Around an open-loop schedule (``prior=`` of the tuning envs) the zero action plays
    the schedule, so a residual then costs in proportion to its square: it pulls the
    agent toward the schedule where the reward pays little for leaving it.
    ``info["action_penalty"]`` has the term.
    """

    def __init__(self, env: gym.Env, weight: float = 0.01):
        super().__init__(env)
        self.weight = _check_weight("ActionPenalty", weight)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        penalty = float(_action_penalty(action, self.weight, 1)[0])
        info["action_penalty"] = penalty
        return obs, reward - penalty, terminated, truncated, info


class ActionPenaltyVector(gym.vector.VectorWrapper):
    """:class:`ActionPenalty` for a native crane vector env (same penalty, row by row;
    like :class:`ForceBudgetVector` it adds no info entry)."""

    def __init__(self, env, weight: float = 0.01):
        super().__init__(env)
        self.weight = _check_weight("ActionPenaltyVector", weight)

    def step(self, actions):
        obs, rewards, terminated, truncated, infos = self.env.step(actions)
        penalty = _action_penalty(actions, self.weight, self.num_envs)
        return obs, np.asarray(rewards, dtype=np.float64) - penalty, terminated, truncated, infos


#: Scalar wrapper -> its native vector counterpart (used by ``agents.envs.make_vec_env``).
VECTOR_WRAPPERS = {
    RandomizedStart: RandomizedStartVector,
    ForceBudget: ForceBudgetVector,
    ActionPenalty: ActionPenaltyVector,
}
