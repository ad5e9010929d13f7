"""The figures of docs/REPRODUCTION.md (matplotlib, Agg backend): analogues of the
paper's Figs. 4-9 for both cases, the ablation without the unmatched disturbance, the
theta x gamma sweep, the literal formulation, the comparison with the classical
baselines (``classical_*``) and the designed surface (``designed_*``).
:data:`FIGURES` names every file with its caption (the report lists the same), and
:func:`draw_all` writes them from a :class:`~tools.reproduction.collect.Results`."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib.pyplot as plt
import numpy as np

from baselines.simulate import BatchRecord

from .collect import CASE_LABELS, CASES, LABELS, LITERAL_LIMITS, NAMES, SIGNALS, TARGET, Results
from .runs import settling_band
from .variants import COMPARED, DESIGNED, LAMBDA_SCALES, TABLE3_NSSTC_VARIANT

COLORS = {"ismc": "tab:blue", "mstc": "tab:orange", "nsstc": "tab:green"}
#: The comparison figures show the force over the first seconds only [s].
FORCE_WINDOW = 10.0
SIGNAL_LABELS = {
    "position": "position error [m]",
    "hook": "hook sway [rad]",
    "payload": "payload sway [rad]",
    "force": "control force [N]",
    "xi": "sliding variable",
}
STATE_LABELS = (
    "cart position x [m]",
    "cart velocity [m/s]",
    "hook sway [rad]",
    "hook rate [rad/s]",
    "payload sway [rad]",
    "payload rate [rad/s]",
)
#: The paper's figure numbers of each case: states, effort, errors.
PAPER_FIGURES = {"zero": (4, 5, 6), "nonzero": (7, 8, 9)}
#: Every file written to ``figures/`` with its caption, in the report's order.
FIGURES = (
    ("fig4_states_zero.png", "Fig. 4: states, zero initial state"),
    ("fig5_effort_zero.png", "Fig. 5: force (with zoom), xi, matched and unmatched uncertainty"),
    ("fig6_errors_zero.png", "Fig. 6: MSE/MAE bars, zero initial state"),
    ("fig7_states_nonzero.png", "Fig. 7: states from X0"),
    ("fig8_effort_nonzero.png", "Fig. 8: force, xi, uncertainties from X0"),
    ("fig9_errors_nonzero.png", "Fig. 9: MSE/MAE bars from X0"),
    ("ablation_effort_zero.png", "force and xi without the unmatched disturbance"),
    ("sweep_theta_gamma.png", "NSSTC theta x gamma sweep"),
    ("literal_formulation.png", 'formulation="paper" runs'),
    ("classical_response_zero.png", "the paper's family next to LQR, LQI, PD, ZVD: zero state"),
    ("classical_response_nonzero.png", "the paper's family next to LQR, LQI, PD, ZVD: from X0"),
    ("designed_states_zero.png", "states with the designed surface, zero initial state"),
    ("designed_effort_zero.png", "force and xi with the designed surface, zero initial state"),
    ("designed_lambda_settling.png", "NSSTC position error: Table 3's F vs the designed F"),
)
#: Colour, line style and width of the comparison figures' states, by variant key
#: (Table 3's NSSTC: "nsstc"). NSSTC on the designed surface is drawn wide: LQR runs on
#: top of it.
COMPARISON_STYLES = {
    "nsstc": ("0.45", "--", 1.0),
    "nsstc-designed": ("tab:green", "-", 2.5),
    "lqr": ("tab:blue", "-", 1.0),
    "lqi": ("tab:orange", "-", 1.0),
    "pd": ("tab:red", "-", 1.0),
    "zvd": ("tab:purple", "-", 1.0),
}


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_states(runs: dict, case: str, path: Path, fig_no: int, title: str | None = None) -> None:
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for n in NAMES:
        r = runs[(case, n)]
        for j, ax in enumerate(axes.flat):
            ax.plot(r.t, r.state[0, :, j], color=COLORS[n], lw=1.0, label=LABELS[n])
    axes[0, 0].axhline(TARGET, color="k", ls=":", lw=0.8)
    for label, ax in zip(STATE_LABELS, axes.flat):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend()
    title = f"Fig. {fig_no} analogue" if title is None else title
    fig.suptitle(f"{title}: states, {CASE_LABELS[case]} (seed 0)")
    _save(fig, path)


def plot_effort(runs: dict, case: str, path: Path, title: str, zoom=(2.0, 2.5)) -> None:
    fig, axes = plt.subplots(3, 2, figsize=(11, 9))
    ax_f, ax_z, ax_xi, ax_xz, ax_m, ax_u = axes.flat
    for n in NAMES:
        r = runs[(case, n)]
        t, force, xi = r.t, r.force[0], r.xi[0]
        sel = (t >= zoom[0]) & (t <= zoom[1])
        ax_f.plot(t, force, color=COLORS[n], lw=0.6, label=LABELS[n])
        ax_z.plot(t[sel], force[sel], color=COLORS[n], lw=0.8)
        ax_xi.plot(t, xi, color=COLORS[n], lw=0.5)
        ax_xz.plot(t[t <= 0.5], xi[t <= 0.5], color=COLORS[n], lw=0.8)
    r = runs[(case, "nsstc")]
    ax_m.plot(r.t, r.matched, color="k", lw=1.0)
    for j, lab in enumerate(("x''", "th_h''", "th_p''")):
        ax_u.plot(r.t[r.t <= 1.0], r.unmatched[0, r.t <= 1.0, j], lw=0.8, label=lab)
    titles = [
        "(a) control force F_c [N]",
        f"(a') zoom {zoom[0]}-{zoom[1]} s",
        "(b) sliding variable xi",
        "(b') xi, first 0.5 s",
        "(c) matched uncertainty d(t) [N]",
        "(d) unmatched uncertainty, first 1 s",
    ]
    for ax, panel in zip(axes.flat, titles):
        ax.set_title(panel, fontsize=10)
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


def plot_sweep(data: Results, path: Path) -> None:
    s = data.settings
    keys = [
        ("peak_force", "peak |F| [N]"),
        ("force_total_variation", "total variation of F [N]"),
        ("peak_xi", "peak |xi|"),
        ("mae_position", "MAE position [m]"),
    ]
    fig, axes = plt.subplots(2, len(keys), figsize=(16, 7))
    for i, case in enumerate(CASES):
        for j, (key, label) in enumerate(keys):
            grid = np.array(
                [[data.sweep[(case, th, ga)][key] for ga in s.gammas] for th in s.thetas]
            )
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


def plot_literal(literal: dict, path: Path) -> None:
    fig, axes = plt.subplots(2, 3, figsize=(14, 6.5))
    for i, case in enumerate(CASES):
        for n in NAMES:
            rec, r = literal[(case, n, "limited")]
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
    limit = LITERAL_LIMITS["limited"]
    fig.suptitle(f'formulation="paper" (A = integrator chain), {limit:g} N actuator limit')
    _save(fig, path)


def comparison_series(data: Results, case: str) -> list[tuple[str, str, BatchRecord]]:
    """``(variant key, label, seed-0 record)`` of the comparison figure."""
    series = [("nsstc", f"{LABELS['nsstc']} (Table 3 F)", data.runs[(case, "nsstc")])]
    for v in COMPARED:
        series.append((v.key, v.label, data.variants[(v.key, True)].records[(case, 1.0)]))
    return series


def plot_comparison(data: Results, case: str, path: Path) -> None:
    panels = ((0, "cart position x [m]"), (2, "hook sway [rad]"), (4, "payload sway [rad]"))
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    for key, label, rec in comparison_series(data, case):
        color, style, width = COMPARISON_STYLES[key]
        for ax, (j, _) in zip(axes.flat, panels):
            ax.plot(rec.t, rec.state[0, :, j], color=color, ls=style, lw=width, label=label)
        early = rec.t <= FORCE_WINDOW
        axes[1, 1].plot(rec.t[early], rec.force[0, early], color=color, ls=style, lw=0.7)
    axes[0, 0].axhline(TARGET, color="k", ls=":", lw=0.8)
    for ax, (_, label) in zip(axes.flat, (*panels, (None, f"force [N], first {FORCE_WINDOW:g} s"))):
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Paper's family next to classical controllers: {CASE_LABELS[case]} (seed 0)")
    _save(fig, path)


def designed_runs(data: Results) -> dict:
    """``(case, name) -> seed-0 record`` of the paper's three on the designed surface."""
    return {
        (case, v.controller): data.variants[(v.key, True)].records[(case, 1.0)]
        for v in DESIGNED
        for case in CASES
    }


def plot_lambda_settling(data: Results, path: Path) -> None:
    """abs(position error) of NSSTC, log scale: Table 3's F vs the designed F, lambdas
    scaled (unmatched ablated), and both F with the paper's disturbances (seed 0)."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharey=True)
    scales = sorted((1.0, *LAMBDA_SCALES))
    shades = dict(zip(scales, (0.45, 0.7, 1.0)))
    keys = {"Table 3": TABLE3_NSSTC_VARIANT.key, "designed": "nsstc-designed"}
    maps = {"Table 3": plt.cm.Blues, "designed": plt.cm.Greens}
    for i, case in enumerate(CASES):
        for surface, key in keys.items():
            ablated = data.variants[(key, False)]
            for scale in scales:
                rec = ablated.records[(case, scale)]
                axes[i, 0].semilogy(
                    rec.t, np.abs(rec.state[0, :, 0] - TARGET), color=maps[surface](shades[scale]),
                    lw=1.0, label=f"{surface} F, lambdas x{scale:g}",
                )  # fmt: skip
        with_d = {"Table 3": data.runs[(case, "nsstc")]}
        with_d["designed"] = data.variants[("nsstc-designed", True)].records[(case, 1.0)]
        for surface, rec in with_d.items():
            axes[i, 1].semilogy(
                rec.t, np.abs(rec.state[0, :, 0] - TARGET), color=maps[surface](1.0), lw=0.8,
                label=f"{surface} F",
            )  # fmt: skip
        band = settling_band(CASES[case][0])
        for j, what in enumerate(("unmatched ablated", "paper's disturbances")):
            ax = axes[i, j]
            ax.axhline(band, color="k", ls=":", lw=0.8, label="2 % band")
            ax.set_ylim(1e-5, 2.0)
            ax.set_title(f"NSSTC-ISM abs(x - x_d) [m], {CASE_LABELS[case]}, {what}", fontsize=9)
            ax.set_xlabel("time [s]")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
    scaled = "/".join(f"x{k:g}" for k in scales)
    fig.suptitle(f"NSSTC-ISM with Table 3's F and the designed F, lambdas {scaled} (seed 0)")
    _save(fig, path)


def draw_all(data: Results, fig_dir: Path) -> None:
    """Write every file of :data:`FIGURES` into ``fig_dir``."""
    fig_dir.mkdir(parents=True, exist_ok=True)
    for case, (a, b, c) in PAPER_FIGURES.items():
        plot_states(data.runs, case, fig_dir / f"fig{a}_states_{case}.png", a)
        plot_effort(data.runs, case, fig_dir / f"fig{b}_effort_{case}.png", f"Fig. {b} analogue")
        plot_errors(data.res, case, fig_dir / f"fig{c}_errors_{case}.png", c)
    plot_effort(
        data.ablation_runs,
        "zero",
        fig_dir / "ablation_effort_zero.png",
        "Ablation without the unmatched disturbance",
    )
    plot_sweep(data, fig_dir / "sweep_theta_gamma.png")
    plot_literal(data.literal, fig_dir / "literal_formulation.png")
    for case in CASES:
        plot_comparison(data, case, fig_dir / f"classical_response_{case}.png")
    runs = designed_runs(data)
    plot_states(runs, "zero", fig_dir / "designed_states_zero.png", 0, title="Designed surface")
    plot_effort(runs, "zero", fig_dir / "designed_effort_zero.png", "Designed surface")
    plot_lambda_settling(data, fig_dir / "designed_lambda_settling.png")
