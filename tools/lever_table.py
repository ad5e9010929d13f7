"""How much the controller-loop envs' actions move their rewards: ``python -m tools.lever_table``.

* (default) the table of ``DPCraneTuning-v0`` returns under each reward preset at the
  corners of the theta and gamma ranges and at Table 3's point, on ``paper-zero``,
  written into :class:`~crane_gym.envs.DPCraneTuningEnv`'s docstring between its
  markers (``--check`` only compares; ``tests/test_lever.py`` checks it);
* ``--safety``: NSSTC at the corners of theta and gamma on a payload twice Table
  2's that the controller does not know, on both paper cases: the share of
  substeps at the actuator limit and the peak payload sway (what
  ``crane_gym.envs.features.SAFE_RANGES`` is drawn from);
* ``--probe``: the ``"paper"`` return of every action channel held at constant
  actions in ``[-1, 1]`` (residual force, reference, switching, and each NSSTC
  tunable), per scenario: the spread of each row is the lever a constant action has.

Every instance of a run shares one seed, so rows differ by their action only.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from baselines.envs import make_residual_vector, make_tuning_vector
from crane_gym import TABLE2
from crane_gym.costs import needs_baseline
from crane_gym.envs.features import SAFE_LIMITS
from crane_gym.envs.step_signals import REWARD_NAMES
from crane_gym.recording import run_batch
from crane_gym.scenarios import PAPER_NONZERO_STATE, PAPER_ZERO_STATE

COMMAND = "python -m tools.lever_table"
ROOT = Path(__file__).resolve().parents[1]
DOCSTRING_FILE = ROOT / "crane_gym" / "envs" / "controller_loop.py"
BEGIN = f"<!-- BEGIN LEVER TABLE: {COMMAND} (do not edit) -->"
END = "<!-- END LEVER TABLE -->"
#: The settings of the table: the corners of the default ranges and Table 3's point.
SETTINGS = ((2.0, 1.0), (2.0, 100.0), (10.0, 1.0), (10.0, 100.0), (3.0, 50.0))
REWARDS = REWARD_NAMES  # every named reward, in the order the envs list them
SEED = 0
#: The payload of the safety check [kg] (Table 2's is 4.5) and the corners it visits.
HEAVY_PAYLOAD = 9.0
SAFETY_THETAS = (2.0, 3.0, 3.5, 4.0, 10.0)
SAFETY_GAMMAS = (1.0, 100.0)
PAPER_CASES = {"paper-zero": PAPER_ZERO_STATE, "paper-nonzero": PAPER_NONZERO_STATE}


def _episode_returns(env, actions, seed: int, options=None) -> np.ndarray:
    """One episode per instance, every instance seeded with ``seed``, each holding its
    row of ``actions``; returns the ``(N,)`` returns."""
    _, returns = run_batch(env, [seed] * env.num_envs, _held(actions), options=options)
    return returns


def _held(actions):
    """A ``predict`` that holds ``actions`` whatever it observes."""
    return lambda obs: actions


def tuning_returns(theta_gamma, reward: str, seed: int = SEED, **env_kwargs):
    """``(returns, gains)`` of ``DPCraneTuning-v0`` holding each ``(theta, gamma)``; the
    gains are those the controller ran with (the actions' image)."""
    settings = np.asarray(theta_gamma, dtype=np.float64)
    env = make_tuning_vector(len(settings), reward=reward, **env_kwargs)
    actions = env.tuning.normalized({"theta": settings[:, 0], "gamma": settings[:, 1]})
    gains = env.tuning.values(actions)
    return _episode_returns(env, actions, seed), np.stack([gains["theta"], gains["gamma"]], 1)


def _header(reward: str) -> str:
    return f"``{reward}``" + (" minus Table 3's" if needs_baseline(reward) else "")


def lever_table(seed: int = SEED) -> str:
    """The Markdown table of the docstring; a reward over the baseline's is shown
    baseline-subtracted (Table 3's row then earns 0)."""
    returns = {
        r: tuning_returns(
            SETTINGS, r, seed, scenario="paper-zero", baseline_subtracted=needs_baseline(r)
        )
        for r in REWARDS
    }
    gains = returns[REWARDS[0]][1]
    lines = [
        f"| theta | gamma | {' | '.join(_header(r) for r in REWARDS)} |",
        "|---|---|" + "---|" * len(REWARDS),
    ]
    for i, (theta, gamma) in enumerate(gains):
        cells = [f"{theta:.4g}", f"{gamma:.4g}"] + [f"{returns[r][0][i]:.4f}" for r in REWARDS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _block(table: str, indent: str = "    ") -> str:
    body = "\n".join(indent + line for line in table.splitlines())
    return f"{indent}{BEGIN}\n{body}\n{indent}{END}"


def docstring_table(text: str) -> str:
    """The table between the markers of ``text`` (a source file or a docstring)."""
    start, stop = text.index(BEGIN) + len(BEGIN), text.index(END)
    return "\n".join(line.strip() for line in text[start:stop].strip().splitlines())


def write_table(path: Path = DOCSTRING_FILE, seed: int = SEED) -> bool:
    """Write the table into ``path``; ``True`` if the file changed."""
    text = path.read_text()
    start = text.index(BEGIN)
    line_start = text.rindex("\n", 0, start) + 1
    stop = text.index(END) + len(END)
    new = text[:line_start] + _block(lever_table(seed)) + text[stop:]
    if new == text:
        return False
    path.write_text(new)
    return True


# Safety on a heavier payload ------------------------------------------------------------
def safety_rows(thetas=SAFETY_THETAS, gammas=SAFETY_GAMMAS, seed: int = SEED):
    """Per paper case and ``(theta, gamma)``: the saturated share of substeps and the
    peak payload sway [rad] of NSSTC (designed on Table 2) on the heavier payload."""
    settings = np.array(list(itertools.product(thetas, gammas)), dtype=np.float64)
    rows = []
    for case, initial in PAPER_CASES.items():
        env = make_tuning_vector(
            len(settings), reward="tracking", params=TABLE2.replace(m_p=HEAVY_PAYLOAD)
        )
        actions = env.tuning.normalized({"theta": settings[:, 0], "gamma": settings[:, 1]})
        gains = env.tuning.values(actions)
        options = {"initial_state": list(initial), "target": 1.0}
        record, _ = run_batch(env, [seed] * env.num_envs, _held(actions), options=options)
        limit = env.actuator.limit
        for i in range(len(settings)):
            end = int(record.end[i])
            force, payload = record.force[i, :end], record.state[i, :end, 4]
            rows.append(
                {
                    "case": case,
                    "theta": float(gains["theta"][i]),
                    "gamma": float(gains["gamma"][i]),
                    "saturated_share": float(np.mean(np.abs(force) >= limit)),
                    "peak_payload": float(np.max(np.abs(payload))),
                    "reason": str(record.reason[i]),
                }
            )
    return rows


def safety_table(rows) -> str:
    lines = [
        f"m_p = {HEAVY_PAYLOAD:g} kg (controller on Table 2); safe: saturated share <= "
        f"{SAFE_LIMITS['saturated_share']:g}, peak payload sway <= "
        f"{SAFE_LIMITS['peak_payload']:g} rad",
        "| case | theta | gamma | saturated share | peak payload [rad] | safe |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        safe = all(r[k] <= v for k, v in SAFE_LIMITS.items()) and not r["reason"]
        lines.append(
            f"| {r['case']} | {r['theta']:g} | {r['gamma']:g} | {r['saturated_share']:.3f} | "
            f"{r['peak_payload']:.3f} | {'yes' if safe else 'no'} |"
        )
    return "\n".join(lines)


# The lever of each channel ---------------------------------------------------------
PROBE_LEVELS = np.linspace(-1.0, 1.0, 9)
PROBE_CHANNELS = (
    ("residual force", make_residual_vector, {"residual": "force"}),
    ("residual reference", make_residual_vector, {"residual": "reference"}),
    ("residual switching", make_residual_vector, {"residual": "switching"}),
    *(
        (f"tuning {name}", make_tuning_vector, {"tunables": (name,)})
        for name in ("theta", "gamma", "lambda1", "lambda2", "lambda3", "lambda4",
                     "surface_blend")
    ),
)  # fmt: skip


def probe_table(scenarios=("paper-zero", "paper-nonzero", "default"), seeds=(SEED,)) -> str:
    """``"paper"`` returns (mean over ``seeds``) of every channel at constant actions."""
    levels = PROBE_LEVELS
    header = " | ".join(f"a={a:+.2f}" for a in levels)
    lines = [
        f"| scenario | channel | {header} | spread |",
        "|---|---|" + "---|" * (len(levels) + 1),
    ]
    for scenario, (label, factory, kwargs) in itertools.product(scenarios, PROBE_CHANNELS):
        total = np.zeros(len(levels))
        for seed in seeds:
            env = factory(len(levels), reward="paper", scenario=scenario, **kwargs)
            total += _episode_returns(env, levels[:, None], seed)
        mean = total / len(seeds)
        cells = " | ".join(f"{v:.2f}" for v in mean)
        lines.append(f"| {scenario} | {label} | {cells} | {np.ptp(mean):.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write (exit 1)")
    parser.add_argument("--safety", action="store_true", help="print the heavy-payload check")
    parser.add_argument("--probe", action="store_true", help="print every channel's lever")
    parser.add_argument("--seeds", type=int, default=1, help="seeds of --probe (0, 1, ...)")
    args = parser.parse_args(argv)
    if args.safety:
        print(safety_table(safety_rows()))
        return 0
    if args.probe:
        print(probe_table(seeds=tuple(range(args.seeds))))
        return 0
    if args.check:
        current = docstring_table(DOCSTRING_FILE.read_text())
        if current != lever_table():
            print(f"the lever table in {DOCSTRING_FILE} is stale: run {COMMAND}")
            return 1
        print("the lever table is current")
        return 0
    changed = write_table()
    print(f"{'wrote' if changed else 'unchanged'}: {DOCSTRING_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
