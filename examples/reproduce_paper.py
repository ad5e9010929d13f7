"""Reproduce Sect. 4 of Shehu & Li (ISMC vs MSTC-ISM vs NSSTC-ISM) and write the report.

    python examples/reproduce_paper.py            # writes docs/REPRODUCTION.md + docs/figures/
    python examples/reproduce_paper.py --quick    # short smoke run into /tmp (not for the docs)

Every number in docs/REPRODUCTION.md comes from this script. It runs:

1. the three controllers (working ``formulation="linearized"``) on the paper's two
   cases in ``DPCraneEnv`` (perturbed plant, 1 ms RK4, controller at every substep
   through ``step_with``), seed 0;
2. the same without the unmatched disturbance (an ablation, for the chattering claim);
3. the same on further seeds with the batched simulator (``baselines.simulate``),
   to tell how robust each claim is to the random unmatched disturbance;
4. a theta x gamma sweep of NSSTC;
5. the literal ``formulation="paper"`` reading, with and without the actuator limit.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib.pyplot as plt
import numpy as np
from tqdm import tqdm

from baselines import PAPER_CONTROLLERS, TABLE3_NSSTC, make_controller
from baselines.simulate import simulate
from crane_gym import metrics, physics
from crane_gym.actuator import DEFAULT_MAX_FORCE
from crane_gym.disturbances import (
    NoUnmatchedDisturbance,
    PaperMatchedDisturbance,
    UniformUnmatchedDisturbance,
)
from crane_gym.envs.dp_crane import PAPER_NONZERO_STATE, PAPER_ZERO_STATE, DPCraneEnv
from crane_gym.params import TABLE2

ROOT = Path(__file__).resolve().parents[1]
COMMAND = "python examples/reproduce_paper.py"
NAMES = ("ismc", "mstc", "nsstc")
LABELS = {"ismc": "ISMC", "mstc": "MSTC-ISM", "nsstc": "NSSTC-ISM"}
COLORS = {"ismc": "tab:blue", "mstc": "tab:orange", "nsstc": "tab:green"}
CASES = {"zero": PAPER_ZERO_STATE, "nonzero": PAPER_NONZERO_STATE}
CASE_LABELS = {"zero": "zero initial state", "nonzero": "X0 = [1.5, 0.4, 0.1, 0, 0.1, 0.1]"}
TARGET = 1.0
#: Paper claims: "about 4 s" / "about 7 s"; "about" is read as within +-25 %.
CLAIMED_SETTLING = {"zero": 4.0, "nonzero": 7.0}
ABOUT = 0.25
#: "ISMC chatters while the others don't": its total variation is 5x theirs or more.
CHATTER_RATIO = 5.0
#: A peak or overshoot is "lower" only if it is lower by more than 1 %.
MARGIN = 0.01
#: "The force blew up" in the literal formulation without an actuator limit [N].
BIG_FORCE = 1e4
#: The physics substep and controller period [s], and the settling band, as text.
DT = DPCraneEnv().dt
BAND = f"{metrics.SETTLING_FRACTION:.0%}"
SIGNALS = ("position", "hook", "payload", "force", "xi")
SIGNAL_LABELS = {
    "position": "position error [m]",
    "hook": "hook sway [rad]",
    "payload": "payload sway [rad]",
    "force": "control force [N]",
    "xi": "sliding variable",
}


@dataclass
class Settings:
    duration: float = 30.0  # [s] long enough for 2 % settling (see the report)
    window: float = 10.0  # [s] the env's default episode, for the 10-s MAE/MSE table
    seeds: tuple[int, ...] = tuple(range(1, 9))
    thetas: tuple[float, ...] = (2.0, 2.5, 3.0, 4.0, 6.0, 10.0)
    gammas: tuple[float, ...] = (0.0, 1.0, 5.0, 20.0, 50.0, 200.0)
    sweep_duration: float = 10.0
    literal_duration: float = 10.0
    out_dir: Path = ROOT / "docs"
    write_doc: bool = True


@dataclass
class Run:
    """One closed-loop run sampled at every substep start."""

    t: np.ndarray
    state: np.ndarray
    force: np.ndarray
    xi: np.ndarray
    w: np.ndarray
    u_eq: np.ndarray
    u_sw: np.ndarray
    matched: np.ndarray
    unmatched: np.ndarray
    terminated: bool
    reason: str = ""
    extra: dict = field(default_factory=dict)

    def trajectory(self, until: float | None = None) -> metrics.Trajectory:
        n = self.t.size if until is None else int(np.searchsorted(self.t, until - 1e-9))
        return metrics.Trajectory(
            self.t[:n], self.state[:n], self.force[:n], TARGET, self.terminated, xi=self.xi[:n]
        )


# Running ------------------------------------------------------------------------
def run_env(
    name: str, x0, *, seed: int = 0, duration: float, unmatched: bool = True, **controller_kwargs
) -> Run:
    """One controller in ``DPCraneEnv`` (the official path), recorded per substep."""
    env_kwargs = {} if unmatched else {"unmatched_disturbance": NoUnmatchedDisturbance()}
    env = DPCraneEnv(episode_duration=duration, **env_kwargs)
    env.reset(seed=seed, options={"initial_state": list(x0), "target": TARGET})
    ctrl = make_controller(name, nominal_params=env.nominal_params, dt=env.dt, **controller_kwargs)
    ctrl.reset(env.state[None], env.reference.state(0.0)[None])
    rows = []

    def input_fn(state, t):
        force = float(ctrl.compute(state[None], env.reference.state(t)[None])[0])
        applied = env.actuator.saturate(force)
        d = env.unmatched_disturbance.sample(t)[0]  # same cell as the env's own draw
        rows.append(
            (
                t,
                *state,
                applied,
                ctrl.xi[0],
                ctrl.w[0],
                ctrl.u_eq[0],
                ctrl.u_sw[0],
                env.matched_disturbance.force(t),
                *d,
            )
        )
        return force

    terminated = truncated = False
    info = {}
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step_with(input_fn)
    a = np.array(rows)
    return Run(
        a[:, 0],
        a[:, 1:7],
        a[:, 7],
        a[:, 8],
        a[:, 9],
        a[:, 10],
        a[:, 11],
        a[:, 12],
        a[:, 13:16],
        terminated,
        info.get("termination_reason", ""),
    )


def run_batch(name: str, x0s, seeds, *, duration: float, bar=None, **kwargs):
    """Batched runs (baselines.simulate) of one controller; returns the BatchRecord."""
    ctrl = make_controller(name, num_envs=len(x0s), **kwargs.pop("controller_kwargs", {}))
    tunables = kwargs.pop("tunables", None)
    if tunables:
        ctrl.set_tunables(**tunables)
    progress = None if bar is None else bar.update
    return simulate(
        ctrl, x0s, target=TARGET, duration=duration, seeds=seeds, progress=progress, **kwargs
    )


# Measurements ---------------------------------------------------------------------
def first_arrival(traj: metrics.Trajectory) -> float:
    """First time the position error enters the metrics module's settling band."""
    e = traj.position_error
    band = metrics.SETTLING_FRACTION * max(
        abs(TARGET - traj.state[0, 0]), metrics.MIN_SETTLING_DISTANCE
    )
    inside = np.flatnonzero(np.abs(e) <= band)
    return float(traj.t[inside[0]]) if inside.size else math.inf


def measure(traj: metrics.Trajectory, u_sw=None) -> dict[str, float]:
    m = metrics.episode_metrics(traj)
    m["first_arrival"] = first_arrival(traj)
    m["peak_xi"] = float(np.max(np.abs(traj.xi)))
    if u_sw is not None:
        m["u_sw_total_variation"] = metrics.total_variation(u_sw)
    return m


# Claims (ERRATA item 10) -------------------------------------------------------------
def _about(value: float, claimed: float) -> bool:
    return abs(value - claimed) <= ABOUT * claimed


def claim_checks(res: dict) -> dict[str, bool]:
    """Each paper claim as a boolean on one set of results ``res[(case, name)]``."""
    out = {}
    for case in CASES:
        settle = [res[(case, n)]["settling_time"] for n in NAMES]
        arrive = [res[(case, n)]["first_arrival"] for n in NAMES]
        out[f"settling_{case}"] = all(_about(s, CLAIMED_SETTLING[case]) for s in settle)
        out[f"arrival_{case}"] = all(_about(s, CLAIMED_SETTLING[case]) for s in arrive)
        tv = {n: res[(case, n)]["force_total_variation"] for n in NAMES}
        out[f"chatter_{case}"] = tv["ismc"] >= CHATTER_RATIO * max(tv["mstc"], tv["nsstc"])
        pk = {n: res[(case, n)]["peak_force"] for n in NAMES}
        out[f"effort_{case}"] = pk["nsstc"] < (1 - MARGIN) * pk["mstc"]
        xi = {n: res[(case, n)]["peak_xi"] for n in NAMES}
        out[f"xi_{case}"] = xi["nsstc"] < (1 - MARGIN) * xi["mstc"]
        ok = True
        for sig in ("force", "xi"):
            for kind in ("mae", "mse"):
                vals = {n: res[(case, n)][f"{kind}_{sig}"] for n in NAMES}
                ok &= min(vals, key=vals.get) == "nsstc"
        out[f"error_{case}"] = ok
    return out


# Figures --------------------------------------------------------------------------
def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_states(runs: dict, case: str, path: Path, fig_no: int) -> None:
    labels = [
        "cart position x [m]",
        "cart velocity [m/s]",
        "hook sway [rad]",
        "hook rate [rad/s]",
        "payload sway [rad]",
        "payload rate [rad/s]",
    ]
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for n in NAMES:
        r = runs[(case, n)]
        for j, ax in enumerate(axes.flat):
            ax.plot(r.t, r.state[:, j], color=COLORS[n], lw=1.0, label=LABELS[n])
    axes[0, 0].axhline(TARGET, color="k", ls=":", lw=0.8)
    for j, ax in enumerate(axes.flat):
        ax.set_ylabel(labels[j])
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend()
    fig.suptitle(f"Fig. {fig_no} analogue: states, {CASE_LABELS[case]} (seed 0)")
    _save(fig, path)


def plot_effort(runs: dict, case: str, path: Path, title: str, zoom=(2.0, 2.5)) -> None:
    fig, axes = plt.subplots(3, 2, figsize=(11, 9))
    ax_f, ax_z, ax_xi, ax_xz, ax_m, ax_u = axes.flat
    for n in NAMES:
        r = runs[(case, n)]
        sel = (r.t >= zoom[0]) & (r.t <= zoom[1])
        ax_f.plot(r.t, r.force, color=COLORS[n], lw=0.6, label=LABELS[n])
        ax_z.plot(r.t[sel], r.force[sel], color=COLORS[n], lw=0.8)
        ax_xi.plot(r.t, r.xi, color=COLORS[n], lw=0.5)
        ax_xz.plot(r.t[r.t <= 0.5], r.xi[r.t <= 0.5], color=COLORS[n], lw=0.8)
    r = runs[(case, "nsstc")]
    ax_m.plot(r.t, r.matched, color="k", lw=1.0)
    for j, lab in enumerate(("x''", "th_h''", "th_p''")):
        ax_u.plot(r.t[r.t <= 1.0], r.unmatched[r.t <= 1.0, j], lw=0.8, label=lab)
    titles = [
        "(a) control force F_c [N]",
        f"(a') zoom {zoom[0]}-{zoom[1]} s",
        "(b) sliding variable xi",
        "(b') xi, first 0.5 s",
        "(c) matched uncertainty d(t) [N]",
        "(d) unmatched uncertainty, first 1 s",
    ]
    for ax, title in zip(axes.flat, titles):
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.set_xlabel("time [s]")
    ax_f.legend()
    ax_u.legend(fontsize=8)
    fig.suptitle(f"{title}: {CASE_LABELS[case]} (seed 0)")
    _save(fig, path)


def plot_errors(res: dict, case: str, path: Path, fig_no: int) -> None:
    fig, axes = plt.subplots(2, len(SIGNALS), figsize=(14, 5.5))
    for i, kind in enumerate(("mse", "mae")):
        for j, sig in enumerate(SIGNALS):
            ax = axes[i, j]
            vals = [res[(case, n)][f"{kind}_{sig}"] for n in NAMES]
            ax.bar([LABELS[n] for n in NAMES], vals, color=[COLORS[n] for n in NAMES])
            ax.set_title(f"{kind.upper()} {SIGNAL_LABELS[sig]}", fontsize=9)
            ax.tick_params(axis="x", labelsize=7)
    fig.suptitle(f"Fig. {fig_no} analogue: MSE (top) and MAE (bottom), {CASE_LABELS[case]}")
    _save(fig, path)


def plot_sweep(sweep: dict, s: Settings, path: Path) -> None:
    keys = [
        ("peak_force", "peak |F| [N]"),
        ("force_total_variation", "total variation of F [N]"),
        ("peak_xi", "peak |xi|"),
        ("mae_position", "MAE position [m]"),
    ]
    fig, axes = plt.subplots(2, len(keys), figsize=(16, 7))
    for i, case in enumerate(CASES):
        for j, (key, label) in enumerate(keys):
            grid = np.array([[sweep[(case, th, ga)][key] for ga in s.gammas] for th in s.thetas])
            ax = axes[i, j]
            im = ax.imshow(grid, aspect="auto", origin="lower", cmap="viridis")
            ax.set_xticks(range(len(s.gammas)), [f"{g:g}" for g in s.gammas])
            ax.set_yticks(range(len(s.thetas)), [f"{t:g}" for t in s.thetas])
            ax.set_xlabel("|gamma| [1/s]")
            ax.set_ylabel("theta")
            ax.set_title(f"{label}, {case}", fontsize=9)
            fig.colorbar(im, ax=ax)
    fig.suptitle(f"NSSTC-ISM theta x gamma sweep ({s.sweep_duration:g} s, seed 0)")
    _save(fig, path)


def plot_literal(lit: dict, path: Path) -> None:
    fig, axes = plt.subplots(2, 3, figsize=(14, 6.5))
    for i, case in enumerate(CASES):
        for n in NAMES:
            rec, r = lit[(case, n, "limited")]
            k = int(rec.end[r])
            t = rec.t[:k]
            axes[i, 0].plot(t, rec.state[r, :k, 0], color=COLORS[n], label=LABELS[n])
            axes[i, 1].plot(t, rec.state[r, :k, 4], color=COLORS[n])
            axes[i, 2].plot(t, rec.force[r, :k], color=COLORS[n], lw=0.6)
        for ax, lab in zip(axes[i], ("cart position [m]", "payload sway [rad]", "force [N]")):
            ax.set_title(f"{lab}, {case}", fontsize=9)
            ax.set_xlabel("time [s]")
            ax.grid(alpha=0.3)
    axes[0, 0].legend()
    fig.suptitle(
        f'formulation="paper" (A = integrator chain), {DEFAULT_MAX_FORCE:g} N actuator limit'
    )
    _save(fig, path)


# Report ---------------------------------------------------------------------------
def fmt(v: float, digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "never"
    if abs(v) >= 10**digits:
        return f"{v:.0f}"
    return f"{v:.{digits}g}"


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def verdict(ok: bool, seed_hits: int | None, n_seeds: int) -> str:
    base = "**holds**" if ok else "**does not hold**"
    if seed_hits is None:
        return base
    return f"{base} (other seeds: {seed_hits}/{n_seeds})"


def eig_text(values: np.ndarray) -> str:
    parts = []
    for v in sorted(values, key=lambda z: (z.real, z.imag)):
        re = round(float(v.real), 3) + 0.0  # no "-0.000"
        if abs(v.imag) < 1e-9:
            parts.append(f"{re:.3f}")
        elif v.imag > 0:
            parts.append(f"{re:.3f} ± {v.imag:.3f}j")
    return ", ".join(parts)


def closed_loop_eigs():
    A_lin, B0 = physics.linearize(TABLE2)
    chain = np.zeros((6, 6))
    chain[0, 1] = chain[2, 3] = chain[4, 5] = 1.0
    F = np.array(TABLE3_NSSTC.surface.F)
    return np.linalg.eigvals(A_lin - np.outer(B0, F)), np.linalg.eigvals(chain - np.outer(B0, F))


def facts() -> dict[str, float]:
    """Derived numbers quoted in the report (so none is typed by hand)."""
    p = TABLE3_NSSTC
    ctrl = make_controller("nsstc")
    gm = np.abs(np.array(p.surface.Gamma))
    ismc = make_controller("ismc").params
    t = np.linspace(0.0, 2 * np.pi, 20001)
    d_max = float(np.max(np.abs(PaperMatchedDisturbance().force(t))))
    amplitude = UniformUnmatchedDisturbance().amplitude
    return {
        "theta": p.theta,
        "y": (p.theta - 1) / p.theta,
        "M": (p.theta - 2) / p.theta,
        "gamma": abs(p.gamma),
        "decay_time": math.log(100.0) / abs(p.gamma),
        "k": ismc.k,
        "eta": ismc.eta,
        "lambda2": p.lambda2,
        "matched_bound": abs(ctrl.gamma_b0) * d_max,
        "unmatched_bound": amplitude * float(gm[1] + gm[3] + gm[5]),
        "floor": p.surface.min_gamma_b,
        "u_eq0": float(p.surface.F[0]) * TARGET,
    }


def min_gamma_b(runs: dict) -> float:
    """Smallest ``|Gamma B(X)|`` met along all recorded states (nominal model)."""
    c = physics.coefficients(TABLE2, friction=False)
    Gm = np.array(TABLE3_NSSTC.surface.Gamma)
    lo = math.inf
    for r in runs.values():
        th, wh, tp, wp = (r.state[:, j] for j in (2, 3, 4, 5))
        _, _, _, b1, b2, b3 = physics.control_affine(np, c, th, wh, tp, wp)
        lo = min(lo, float(np.min(np.abs(Gm[1] * b1 + Gm[3] * b2 + Gm[5] * b3))))
    return lo


def write_report(s: Settings, data: dict, path: Path) -> None:
    res, res10, abl, seeds_ok = data["res"], data["res10"], data["abl"], data["seeds_ok"]
    checks, abl_checks = claim_checks(res), claim_checks(abl)
    n_seeds = len(s.seeds)
    hits = {k: sum(ok[k] for ok in seeds_ok) for k in checks}
    eig_lin, eig_chain = data["eigs"]
    fx = data["facts"]
    slow = sorted({round(-float(v.real), 6) for v in eig_lin})[:2]
    L = []
    w = L.append
    w("# Reproducing Shehu & Li, Sect. 4: ISMC vs MSTC-ISM vs NSSTC-ISM\n")
    w(
        f"Generated by `{COMMAND}` (runtime {data['runtime']:.0f} s); do not edit by hand. "
        f"Figures are in `docs/figures/`. Metrics come from `crane_gym.metrics` "
        f"(version {metrics.METRICS_VERSION}).\n"
    )
    w("## Setup\n")
    w(
        f"* Plant: `DPCraneEnv` (Table 2, eq. 7 friction, Assumption 4 disturbances: matched "
        f"`2 sin 3t + cos t + 2` N, unmatched uniform in [-0.1, 0.1] on the three accelerations, "
        f"held {data['unmatched_period'] * 1000:g} ms), RK4 at {1 / DT:g} Hz, actuator limit "
        f"{DEFAULT_MAX_FORCE:g} N. The controllers use the nominal, friction-free Table 2 model "
        f"and run at every {DT * 1000:g} ms substep (`DPCraneEnv.step_with`)."
    )
    w(
        "* Cases: zero initial state and `X0 = [1.5, 0.4, 0.1, 0, 0.1, 0.1]`, "
        f"target {TARGET:g} m; "
        f"seed 0 for the figures and main tables, seeds {s.seeds[0]}-{s.seeds[-1]} "
        f"(batched simulator `baselines.simulate`) for the robustness counts."
    )
    w(
        f"* Duration {s.duration:g} s rather than the env's {s.window:g}-s episode (the paper "
        "does not give its horizon): on the surface the error follows `A_lin - B0 F`, whose "
        "slowest modes decay as "
        + " and ".join(f"exp({-tau:.3g} t) (time constant {1 / tau:.2g} s)" for tau in slow)
        + " (measured settling times below). MAE/MSE are also given over "
        f"the first {s.window:g} s."
    )
    w(
        f"* The batched simulator agrees with `DPCraneEnv` to {data['agreement']:.1e} "
        f"(max state difference over {data['agreement_duration']:g} s, all three controllers).\n"
    )
    w("## Choices where the paper is ambiguous (ERRATA 4-9)\n")
    choices = [
        ["4", "Table 3 `G` row", "is `Gamma` of eq. (11)"],
        [
            "5",
            "`A` in eq. (10)",
            '`formulation="linearized"` (default): `A` = Jacobian of the '
            "nominal drift at the target, `G` = nonlinear remainder, surface integral with "
            '`Gamma (A_lin - B(X) F) e`. `formulation="paper"`: integrator chain, as printed',
        ],
        [
            "6",
            "NSSTC exponents, theta",
            "`y = (theta-1)/theta`, `M = (theta-2)/theta`; "
            f"theta = {fx['theta']:g} (smallest integer with M > 0, i.e. a continuous `w'`; "
            f"y = {fx['y']:.3g}, M = {fx['M']:.3g})",
        ],
        [
            "7",
            "sign of gamma",
            f"factor `exp(-abs(gamma) t)`, abs(gamma) = {fx['gamma']:g}; "
            "t = controller clock since reset",
        ],
        [
            "8",
            "ISMC `k`, `eta`",
            f"k = {fx['k']:g} (= lambda2 = {fx['lambda2']:g}), "
            f"eta = {fx['eta']:g} (= lambda1; above abs(Gamma B0) max d(t) = "
            f"{fx['matched_bound']:.3g})",
        ],
        ["9", "`(GB)^-1` in eqs. (22), (47)", "`(Gamma B)^-1`; all three laws act on xi' = v"],
        [
            "-",
            "MSTC switching",
            "`u_sw = (Gamma B)^-1 [-lambda1 abs(xi)^(1/2) sgn xi - lambda2 xi + w]`"
            " by analogy with eq. (22)",
        ],
        [
            "-",
            "singular `Gamma B`",
            f"construction fails if abs(Gamma B0) < {fx['floor']:g}; "
            f"at run time abs(Gamma B(X)) is floored at {fx['floor']:g} (never reached: min "
            "over all runs "
            f"{data['min_gamma_b']:.3f}, `Gamma B0` = {data['gamma_b0']:.3f})",
        ],
        ["-", "friction", "not in the controllers' model: part of the matched uncertainty"],
        [
            "-",
            "integration of xi, w",
            f"explicit Euler at {DT * 1000:g} ms, force held over each substep",
        ],
    ]
    w(table(["ERRATA", "question", "choice"], choices) + "\n")
    w("## Closed-loop eigenvalues with Table 3's F\n")
    w(f"* `eig(A_lin - B0 F)` = {eig_text(eig_lin)}: Hurwitz.")
    zeros = int(np.sum(np.abs(eig_chain) < 1e-9))
    w(f"* `eig(A_chain - B0 F)` = {eig_text(eig_chain)}: {zeros} eigenvalues at 0 (ERRATA 5).\n")

    w("## Claims (ERRATA item 10)\n")
    w(
        f"'About T s' is read as within ±{ABOUT:.0%} of T; 'ISMC chatters while the others "
        f"don't' as ISMC's total variation of the force being ≥ {CHATTER_RATIO:g}x both others'; "
        f"'lower' as lower by more than {MARGIN:.0%}. Verdicts are for seed 0; the count says on "
        f"how many of the {n_seeds} other seeds the claim holds.\n"
    )

    def per(case, key, digits=3, unit=""):
        def one(v):
            return fmt(v, digits) + ("" if math.isinf(v) else unit)

        return ", ".join(f"{LABELS[n]} {one(res[(case, n)][key])}" for n in NAMES)

    rows = []
    for case, label in (("zero", "~4 s from zero state"), ("nonzero", "~7 s from X0")):
        rows.append(
            [
                f"cart tracks 1 m in {label} ({BAND} settling, stays)",
                per(case, "settling_time", unit=" s"),
                verdict(checks[f"settling_{case}"], hits[f"settling_{case}"], n_seeds),
            ]
        )
        rows.append(
            [
                f"same, read as first arrival in the {BAND} band",
                per(case, "first_arrival", unit=" s"),
                verdict(checks[f"arrival_{case}"], hits[f"arrival_{case}"], n_seeds),
            ]
        )
    for case in CASES:
        rows.append(
            [
                f"ISMC chatters, MSTC/NSSTC don't ({case}; total variation of F)",
                per(case, "force_total_variation", 4, " N"),
                verdict(checks[f"chatter_{case}"], hits[f"chatter_{case}"], n_seeds),
            ]
        )
        rows.append(
            [
                f"same without the unmatched disturbance (ablation, {case})",
                ", ".join(
                    f"{LABELS[n]} {fmt(abl[(case, n)]['force_total_variation'], 4)} N"
                    for n in NAMES
                ),
                verdict(abl_checks[f"chatter_{case}"], None, n_seeds),
            ]
        )
    for case in CASES:
        rows.append(
            [
                f"NSSTC peak control effort below MSTC's ({case})",
                per(case, "peak_force", 4, " N"),
                verdict(checks[f"effort_{case}"], hits[f"effort_{case}"], n_seeds),
            ]
        )
    for case in CASES:
        rows.append(
            [
                f"NSSTC suppresses the sliding-variable overshoot ({case}; peak abs(xi))",
                per(case, "peak_xi"),
                verdict(checks[f"xi_{case}"], hits[f"xi_{case}"], n_seeds),
            ]
        )
    for case in CASES:
        rows.append(
            [
                f"NSSTC has the lowest MAE and MSE of force and xi ({case})",
                "MAE F: " + per(case, "mae_force") + "; MAE xi: " + per(case, "mae_xi"),
                verdict(checks[f"error_{case}"], hits[f"error_{case}"], n_seeds),
            ]
        )
    w(table(["paper claim", "measured (seed 0)", "holds?"], rows) + "\n")
    w(_summary(checks, abl_checks, res, abl, data))

    w("## Metrics, seed 0, full run\n")
    keys = [
        ("settling_time", "settling [s]"),
        ("first_arrival", "first arrival [s]"),
        ("peak_force", "peak abs(F) [N]"),
        ("force_total_variation", "TV(F) [N]"),
        ("peak_xi", "peak abs(xi)"),
        ("peak_hook", "peak th_h"),
        ("peak_payload", "peak th_p"),
        ("residual_payload", "residual th_p"),
        ("final_position_error", "final abs(e) [m]"),
        ("mae_position", "MAE e"),
        ("mse_position", "MSE e"),
        ("mae_payload", "MAE th_p"),
        ("mae_force", "MAE F"),
        ("mse_force", "MSE F"),
        ("mae_xi", "MAE xi"),
        ("mse_xi", "MSE xi"),
        ("success", "success"),
    ]
    header = ["case", "controller"] + [k[1] for k in keys]
    rows = [
        [case, LABELS[n]] + [fmt(res[(case, n)][k]) for k, _ in keys]
        for case in CASES
        for n in NAMES
    ]
    w(table(header, rows) + "\n")
    w(f"### MAE / MSE over the first {s.window:g} s\n")
    header = ["case", "controller"] + [
        f"{k.upper()} {sig}" for sig in SIGNALS for k in ("mae", "mse")
    ]
    rows = [
        [case, LABELS[n]]
        + [fmt(res10[(case, n)][f"{k}_{sig}"]) for sig in SIGNALS for k in ("mae", "mse")]
        for case in CASES
        for n in NAMES
    ]
    w(table(header, rows) + "\n")
    w("### Without the unmatched disturbance (ablation), full run\n")
    rows = [
        [case, LABELS[n]] + [fmt(abl[(case, n)][k]) for k, _ in keys]
        for case in CASES
        for n in NAMES
    ]
    w(table(["case", "controller"] + [k[1] for k in keys], rows) + "\n")
    peak_all = data["peak_all"]
    w("## Actuator limit\n")
    w(
        f"The largest force any working-formulation run asked for (all cases, seeds, the "
        f"ablation and the sweep) is {peak_all:.1f} N, below the {DEFAULT_MAX_FORCE:g} N limit of "
        f"`crane_gym/actuator.py`, so no run saturated. The peak is set at t = 0 by "
        f"`u_eq = -F e(0)` ({data['facts']['u_eq0']:.4g} N from the zero state), identical "
        "for the three laws since "
        f"xi(0) = w(0) = 0.\n"
    )
    w(figure_list())
    w(_sweep_section(data["sweep"], s))
    w(_literal_section(data["literal"], s))
    path.write_text("\n".join(L) + "\n")


def secs(v: float) -> str:
    return "never" if math.isinf(v) else f"{fmt(v)} s"


def _summary(checks, abl_checks, res, abl, data) -> str:
    """The plain-words list of what does and does not reproduce, from the numbers."""
    lines = ["### In plain words\n"]
    spread = max(
        max(v) / min(v) - 1.0
        for case in CASES
        for sig in ("position", "hook", "payload")
        for v in [[res[(case, n)][f"mae_{sig}"] for n in NAMES]]
    )
    lines.append(
        "* All three controllers share Table 3's surface and `u_eq`; on the surface the error "
        "obeys `e' = (A_lin - B0 F) e`, so their state responses are almost identical (MAE of "
        f"position and sways differ by at most {spread:.2%} between controllers) and are set "
        "by `F`, not by the switching law."
    )
    over = (
        max(np.max(r.state[:, 0]) for k, r in data["runs"].items() if k[0] == "zero") - TARGET
    ) / TARGET
    parts = []
    for case in CASES:
        n = "nsstc"
        parts.append(
            f"{case}: first arrival {secs(res[(case, n)]['first_arrival'])}, {BAND} settling "
            f"{secs(res[(case, n)]['settling_time'])} with / "
            f"{secs(abl[(case, n)]['settling_time'])}"
            f" without the unmatched disturbance (claimed about {CLAIMED_SETTLING[case]:g} s)"
        )
    arrival_ok = [c for c in CASES if checks[f"arrival_{c}"]]
    finite = [
        [res[(c, n)]["settling_time"] for n in NAMES]
        for c in CASES
        if all(math.isfinite(res[(c, n)]["settling_time"]) for n in NAMES)
    ]
    settle_spread = max((max(v) - min(v) for v in finite), default=0.0)
    lines.append(
        f"* Settling (NSSTC; the three controllers' settling times differ by at most "
        f"{settle_spread:.2g} s): {'; '.join(parts)}. From the zero state the cart peaks at "
        f"{over:.0%} above the target. The paper's times match "
        + (
            f"only the first arrival from the {' and '.join(arrival_ok)} state."
            if arrival_ok
            else "neither the settling nor the first arrival."
        )
    )
    tv = {
        c: res[(c, "ismc")]["force_total_variation"] / res[(c, "mstc")]["force_total_variation"]
        for c in CASES
    }
    tv_abl = {
        c: abl[(c, "ismc")]["force_total_variation"]
        / max(abl[(c, n)]["force_total_variation"] for n in ("mstc", "nsstc"))
        for c in CASES
    }
    lines.append(
        "* Chattering: with the paper's unmatched disturbance the random kicks `Gamma Delta` "
        f"(up to {data['facts']['unmatched_bound']:.3g} in xi' with Table 3's Gamma) keep xi "
        "off the surface and every law turns them into force variation: ISMC's total variation "
        "is " + ", ".join(f"{tv[c]:.2f}x MSTC's ({c})" for c in CASES) + ". Without the "
        f"unmatched part ISMC's sgn term chatters at {1 / DT:g} Hz and its total variation is "
        + ", ".join(f"{tv_abl[c]:.0f}x the larger of the others' ({c})" for c in CASES)
        + (": the paper's picture." if all(abl_checks[f"chatter_{c}"] for c in CASES) else ".")
    )
    pk = {c: (res[(c, "nsstc")]["peak_force"], res[(c, "mstc")]["peak_force"]) for c in CASES}
    lines.append(
        "* Peak effort: from the zero state the peak is at t = 0, `-F e(0)` = "
        f"{data['facts']['u_eq0']:.4g} N, the same for every law since xi(0) = w(0) = 0 "
        f"(NSSTC {pk['zero'][0]:.4g} N vs MSTC {pk['zero'][1]:.4g} N); from X0 NSSTC peaks "
        f"at {pk['nonzero'][0]:.4g} N vs MSTC's {pk['nonzero'][1]:.4g} N."
    )
    xi = {c: (res[(c, "nsstc")]["peak_xi"], res[(c, "mstc")]["peak_xi"]) for c in CASES}
    xi_abl = {c: (abl[(c, "nsstc")]["peak_xi"], abl[(c, "mstc")]["peak_xi"]) for c in CASES}
    lines.append(
        "* Sliding variable: NSSTC's peak abs(xi) is "
        + ", ".join(f"{xi[c][0]:.3g} vs MSTC's {xi[c][1]:.3g} ({c})" for c in CASES)
        + "; without the unmatched disturbance "
        + ", ".join(f"{xi_abl[c][0]:.3g} vs {xi_abl[c][1]:.3g} ({c})" for c in CASES)
        + f". Its linear term `lambda2 xi exp(-{data['facts']['gamma']:g} t)` is below 1 % "
        f"after {data['facts']['decay_time']:.2g} s and `abs(xi)^{data['facts']['y']:.3g}` is "
        "weaker than `abs(xi)^0.5` for abs(xi) < 1, so NSSTC holds xi less tightly than MSTC"
        + (
            ": the overshoot is larger, not suppressed."
            if all(xi[c][0] > xi[c][1] and xi_abl[c][0] > xi_abl[c][1] for c in CASES)
            else "."
        )
    )
    low = []
    for case in CASES:
        for sig in SIGNALS:
            for kind in ("mae", "mse"):
                vals = {n: res[(case, n)][f"{kind}_{sig}"] for n in NAMES}
                low.append([case, sig, kind.upper(), LABELS[min(vals, key=vals.get)]])
    force_low = sorted({r[3] for r in low if r[1] == "force"})
    xi_high = set()
    for case in CASES:
        for kind in ("mae", "mse"):
            vals = {n: res[(case, n)][f"{kind}_xi"] for n in NAMES}
            xi_high.add(LABELS[max(vals, key=vals.get)])
    lines.append(
        f"* MAE/MSE: lowest force MAE/MSE: {', '.join(force_low)}; highest xi MAE/MSE: "
        f"{', '.join(sorted(xi_high))}. Lowest per signal (seed 0, full run):\n"
    )
    lines.append(table(["case", "signal", "criterion", "lowest"], low))
    lines.append("")
    return "\n".join(lines)


def figure_list() -> str:
    items = [
        ("fig4_states_zero.png", "Fig. 4: states, zero initial state"),
        (
            "fig5_effort_zero.png",
            "Fig. 5: force (with zoom), xi, matched and unmatched uncertainty",
        ),
        ("fig6_errors_zero.png", "Fig. 6: MSE/MAE bars, zero initial state"),
        ("fig7_states_nonzero.png", "Fig. 7: states from X0"),
        ("fig8_effort_nonzero.png", "Fig. 8: force, xi, uncertainties from X0"),
        ("fig9_errors_nonzero.png", "Fig. 9: MSE/MAE bars from X0"),
        ("ablation_effort_zero.png", "force and xi without the unmatched disturbance"),
        ("sweep_theta_gamma.png", "NSSTC theta x gamma sweep"),
        ("literal_formulation.png", 'formulation="paper" runs'),
    ]
    lines = ["## Figures\n"]
    lines += [f"* [{text}](figures/{name})" for name, text in items]
    return "\n".join(lines) + "\n"


def _sweep_section(sweep: dict, s: Settings) -> str:
    lines = [f"## theta x gamma sweep (NSSTC-ISM, {s.sweep_duration:g} s, seed 0)\n"]
    lines.append(
        "gamma = 0 means no decay (the `lambda2 xi` term stays on, as in MSTC). "
        "See `figures/sweep_theta_gamma.png`.\n"
    )
    for case in CASES:
        rows = []
        for th, ga in itertools.product(s.thetas, s.gammas):
            m = sweep[(case, th, ga)]
            rows.append(
                [
                    f"{th:g}",
                    f"{ga:g}",
                    fmt(m["peak_force"], 4),
                    fmt(m["force_total_variation"], 4),
                    fmt(m["peak_xi"]),
                    fmt(m["mae_xi"]),
                    fmt(m["mae_force"]),
                    fmt(m["mae_position"], 4),
                    fmt(m["peak_payload"]),
                ]
            )
        lines.append(f"### {CASE_LABELS[case]}\n")
        lines.append(
            table(
                [
                    "theta",
                    "abs(gamma)",
                    "peak abs(F) [N]",
                    "TV(F) [N]",
                    "peak abs(xi)",
                    "MAE xi",
                    "MAE F",
                    "MAE e",
                    "peak th_p",
                ],
                rows,
            )
            + "\n"
        )
    lines.append("Spread over the grid (max/min - 1):\n")
    rows = []
    for key in (
        "peak_force",
        "force_total_variation",
        "peak_xi",
        "mae_force",
        "mae_position",
        "peak_payload",
    ):
        spread = []
        for case in CASES:
            vals = np.array([sweep[(case, th, ga)][key] for th in s.thetas for ga in s.gammas])
            spread.append(f"{vals.max() / vals.min() - 1:.1%}")
        rows.append([key, *spread])
    lines.append(table(["metric", *CASES], rows) + "\n")
    return "\n".join(lines)


def _literal_section(lit: dict, s: Settings) -> str:
    lines = ['## The literal formulation (`formulation="paper"`)\n']
    lines.append(
        f"`A` = integrator chain, `u_eq = -(Gamma B)^-1 Gamma G - F e`, perturbed plant, "
        f"up to {s.literal_duration:g} s. See `figures/literal_formulation.png`.\n"
    )
    rows = []
    for case in CASES:
        for n in NAMES:
            (lim, i), (free, j) = lit[(case, n, "limited")], lit[(case, n, "unlimited")]
            sat = np.flatnonzero(np.abs(lim.force[i]) >= DEFAULT_MAX_FORCE - 1e-9)
            big = np.flatnonzero(np.abs(free.force[j]) >= BIG_FORCE)
            rows.append(
                [
                    case,
                    LABELS[n],
                    fmt(lim.t[sat[0]]) if sat.size else "never",
                    fmt(lim.t[lim.end[i] - 1]) if lim.terminated[i] else "no",
                    lim.reason[i] or "-",
                    fmt(free.t[big[0]]) if big.size else "never",
                    fmt(free.t[free.end[j] - 1]) if free.terminated[j] else "no",
                    free.reason[j] or "-",
                ]
            )
    lines.append(
        table(
            [
                "case",
                "controller",
                f"{DEFAULT_MAX_FORCE:g} N limit: first saturation [s]",
                "terminates at [s]",
                "reason",
                f"no limit: abs(F) > {BIG_FORCE:g} N at [s]",
                "terminates at [s]",
                "reason",
            ],
            rows,
        )
        + "\n"
    )
    return "\n".join(lines)


# Main -----------------------------------------------------------------------------
def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--quick", action="store_true", help="short smoke run into --out-dir")
    p.add_argument("--out-dir", type=Path, default=None, help="default: docs/ (or a tmp dir)")
    args = p.parse_args(argv)
    s = Settings()
    if args.quick:
        s = Settings(
            duration=3.0,
            window=2.0,
            seeds=(1,),
            thetas=(2.0, 3.0),
            gammas=(0.0, 50.0),
            sweep_duration=1.0,
            literal_duration=2.0,
            out_dir=args.out_dir or Path("/tmp/crane_repro_quick"),
        )
    elif args.out_dir is not None:
        s.out_dir = args.out_dir
    fig_dir = s.out_dir / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    data = collect(s)
    data["runtime"] = time.perf_counter() - start
    runs, res = data["runs"], data["res"]
    for case, (a, b, c) in {"zero": (4, 5, 6), "nonzero": (7, 8, 9)}.items():
        plot_states(runs, case, fig_dir / f"fig{a}_states_{case}.png", a)
        plot_effort(runs, case, fig_dir / f"fig{b}_effort_{case}.png", f"Fig. {b} analogue")
        plot_errors(res, case, fig_dir / f"fig{c}_errors_{case}.png", c)
    plot_effort(
        data["abl_runs"],
        "zero",
        fig_dir / "ablation_effort_zero.png",
        "Ablation without the unmatched disturbance",
    )
    plot_sweep(data["sweep"], s, fig_dir / "sweep_theta_gamma.png")
    plot_literal(data["literal"], fig_dir / "literal_formulation.png")
    write_report(s, data, s.out_dir / "REPRODUCTION.md")
    print(
        f"wrote {s.out_dir / 'REPRODUCTION.md'} and {fig_dir} in "
        f"{time.perf_counter() - start:.0f} s"
    )
    return 0


def collect(s: Settings) -> dict:
    """Run everything; returns the raw runs and measured metrics."""
    data: dict = {}
    runs, abl_runs = {}, {}
    jobs = [(case, n, unm) for unm in (True, False) for case in CASES for n in NAMES]
    for case, n, unm in tqdm(jobs, desc="env runs (seed 0)"):
        (runs if unm else abl_runs)[(case, n)] = run_env(
            n, CASES[case], duration=s.duration, unmatched=unm
        )
    data["runs"], data["abl_runs"] = runs, abl_runs
    data["res"] = {k: measure(r.trajectory(), r.u_sw) for k, r in runs.items()}
    data["res10"] = {k: measure(r.trajectory(s.window)) for k, r in runs.items()}
    data["abl"] = {k: measure(r.trajectory(), r.u_sw) for k, r in abl_runs.items()}

    # Batched simulator vs env (short), then the other seeds.
    agree_t = min(2.0, s.duration)
    worst = 0.0
    for n in NAMES:
        rec = run_batch(n, list(CASES.values()), 0, duration=agree_t)
        for i, case in enumerate(CASES):
            k = rec.t.size
            worst = max(worst, float(np.max(np.abs(rec.state[i] - runs[(case, n)].state[:k]))))
    data["agreement"], data["agreement_duration"] = worst, agree_t
    x0s = [CASES[c] for c in CASES for _ in s.seeds]
    seeds = [sd for _ in CASES for sd in s.seeds]
    per_seed = [dict() for _ in s.seeds]
    peak_all = max(m["peak_force"] for m in (*data["res"].values(), *data["abl"].values()))
    steps = int(round(s.duration / 1e-3))
    with tqdm(total=steps * len(NAMES), desc=f"seeds {s.seeds[0]}-{s.seeds[-1]}") as bar:
        for n in NAMES:
            rec = run_batch(n, x0s, seeds, duration=s.duration, bar=bar)
            for i in range(len(x0s)):
                case = list(CASES)[i // len(s.seeds)]
                m = measure(rec.trajectory(i), rec.u_sw[i])
                per_seed[i % len(s.seeds)][(case, n)] = m
                peak_all = max(peak_all, m["peak_force"])
    data["seeds_ok"] = [claim_checks(r) for r in per_seed]

    grid = list(itertools.product(s.thetas, s.gammas))
    sweep = {}
    steps = int(round(s.sweep_duration / 1e-3))
    with tqdm(total=steps, desc="theta x gamma sweep") as bar:
        x0s = [CASES[c] for c in CASES for _ in grid]
        tun = {
            "theta": [th for _ in CASES for th, _ in grid],
            "gamma": [ga for _ in CASES for _, ga in grid],
        }
        rec = run_batch("nsstc", x0s, 0, duration=s.sweep_duration, bar=bar, tunables=tun)
        for i in range(len(x0s)):
            case = list(CASES)[i // len(grid)]
            th, ga = grid[i % len(grid)]
            sweep[(case, th, ga)] = measure(rec.trajectory(i))
            peak_all = max(peak_all, sweep[(case, th, ga)]["peak_force"])
    data["sweep"], data["peak_all"] = sweep, peak_all

    literal = {}
    for n in tqdm(NAMES, desc='formulation="paper"'):
        for limit, label in ((DEFAULT_MAX_FORCE, "limited"), (1e12, "unlimited")):
            rec = run_batch(
                n,
                list(CASES.values()),
                0,
                duration=s.literal_duration,
                max_force=limit,
                controller_kwargs={"formulation": "paper"},
            )
            for i, case in enumerate(CASES):
                literal[(case, n, label)] = (rec, i)
    data["literal"] = literal
    data["eigs"] = closed_loop_eigs()
    data["facts"] = facts()
    data["min_gamma_b"] = min_gamma_b({**runs, **abl_runs})
    data["gamma_b0"] = make_controller("nsstc").gamma_b0
    data["unmatched_period"] = DPCraneEnv().unmatched_disturbance.period
    assert set(PAPER_CONTROLLERS) == set(NAMES)
    return data


if __name__ == "__main__":
    sys.exit(main())
