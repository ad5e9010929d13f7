"""Training-time env wrappers (usable as rl-zoo3 ``env_wrapper`` entries)."""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from .scenarios import get_scenario

__all__ = ["ForceBudget", "ForceBudgetVector", "RandomizedStart", "RandomizedStartVector"]

_WRAPPER_STREAM = 0x7A11


class _StartMixture:
    """The scenario mixture both wrappers draw from."""

    def __init__(self, scenarios: Sequence[str], weights: Sequence[float] | None, owner: str):
        if len(scenarios) == 0:
            raise ValueError(f"{owner}.scenarios must name at least one scenario")
        self.scenarios = [get_scenario(name) for name in scenarios]
        w = np.ones(len(self.scenarios)) if weights is None else np.asarray(weights, float)
        if w.shape != (len(self.scenarios),) or np.any(w < 0) or not w.sum() > 0:
            raise ValueError(
                f"{owner}.weights must be {len(self.scenarios)} non-negative numbers "
                f"with a positive sum, got {weights!r}"
            )
        self.weights = w / w.sum()
        self.rng = np.random.default_rng()

    def reseed(self, seeds) -> None:
        self.rng = np.random.default_rng([_WRAPPER_STREAM, *(int(s) for s in seeds)])

    def draw(self) -> dict:
        scenario = self.scenarios[self.rng.choice(len(self.scenarios), p=self.weights)]
        return scenario.reset_options(int(self.rng.integers(2**31)))


class RandomizedStart(gym.Wrapper):
    """Start each episode from a scenario drawn from a mixture (training curriculum).

    On every ``reset`` without an explicit ``options["initial_state"]`` it picks one of
    ``scenarios`` (with ``weights``) and starts from that scenario's state for a seed
    drawn from the wrapper's own generator. That generator is reseeded by
    ``reset(seed=...)``, so seeded resets are reproducible.
    """

    def __init__(
        self,
        env: gym.Env,
        scenarios: Sequence[str] = ("paper-zero", "paper-nonzero", "random-ic"),
        weights: Sequence[float] | None = None,
    ):
        super().__init__(env)
        self.mixture = _StartMixture(scenarios, weights, "RandomizedStart")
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
    (``(N, 6)``) and ``options["target"]`` (``(N,)``).
    """

    def __init__(
        self,
        env: gym.vector.VectorEnv,
        scenarios: Sequence[str] = ("paper-zero", "paper-nonzero", "random-ic"),
        weights: Sequence[float] | None = None,
    ):
        super().__init__(env)
        self.mixture = _StartMixture(scenarios, weights, "RandomizedStartVector")

    def reset(self, *, seed=None, options=None):
        seeds = seed if isinstance(seed, (list, tuple)) else [seed]
        given = [s for s in seeds if s is not None]
        if given:
            self.mixture.reseed(given)
        options = dict(options or {})
        if "initial_state" not in options:
            n = self.num_envs
            mask = np.asarray(options.get("reset_mask", np.ones(n, dtype=bool)), dtype=bool)
            states = np.zeros((n, 6))
            targets = np.full(n, self.mixture.scenarios[0].target)  # unmasked rows: ignored
            for i in np.flatnonzero(mask):
                drawn = self.mixture.draw()
                states[i], targets[i] = drawn["initial_state"], drawn["target"]
            options.update(initial_state=states, target=targets)
        return self.env.reset(seed=seed, options=options)


#: Scalar wrapper -> native vector counterpart (used by ``agents.envs.make_vec_env``).
RandomizedStart.VECTOR_WRAPPER = RandomizedStartVector


def _budget_penalty(force, budget: float, weight: float, scale: float):
    excess = np.maximum(np.abs(np.asarray(force, dtype=np.float64)) - budget, 0.0)
    return weight * (excess / scale) ** 2


def _check_budget(owner: str, budget, weight, scale) -> tuple[float, float, float]:
    values = {"budget": budget, "weight": weight, "scale": scale}
    for name, value in values.items():
        if not (np.isfinite(value) and value >= 0.0) or (name != "weight" and value == 0.0):
            raise ValueError(f"{owner}.{name} must be finite and > 0 (weight >= 0), got {value!r}")
    return float(budget), float(weight), float(scale)


class ForceBudget(gym.Wrapper):
    """Reward shaping against force peaks: subtract
    ``weight * ((|F| - budget)+ / scale)^2`` with ``F = info["force"]``, the applied
    cart force at the end of the step [N]. ``info["force_budget_penalty"]`` has the term.

    A residual agent otherwise learns to add its largest push at the start, on top of
    the controller's own initial peak; the task asks for no larger peak force.
    """

    def __init__(self, env: gym.Env, budget: float = 90.0, weight: float = 50.0, scale=250.0):
        super().__init__(env)
        self.budget, self.weight, self.scale = _check_budget("ForceBudget", budget, weight, scale)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        penalty = float(_budget_penalty(info["force"], self.budget, self.weight, self.scale))
        info["force_budget_penalty"] = penalty
        return obs, reward - penalty, terminated, truncated, info


class ForceBudgetVector(gym.vector.VectorWrapper):
    """:class:`ForceBudget` for a native crane vector env (``infos["force"]`` is ``(N,)``)."""

    def __init__(self, env, budget: float = 90.0, weight: float = 50.0, scale=250.0):
        super().__init__(env)
        self.budget, self.weight, self.scale = _check_budget(
            "ForceBudgetVector", budget, weight, scale
        )

    def step(self, actions):
        obs, rewards, terminated, truncated, infos = self.env.step(actions)
        penalty = _budget_penalty(infos["force"], self.budget, self.weight, self.scale)
        return obs, np.asarray(rewards, dtype=np.float64) - penalty, terminated, truncated, infos


ForceBudget.VECTOR_WRAPPER = ForceBudgetVector
