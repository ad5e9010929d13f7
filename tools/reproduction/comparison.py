"""The report section that sets the paper's three controllers (Table 3's ``F``) next to
NSSTC-ISM on the designed surface and the classical baselines (LQR, LQI, PD, ZVD):
one comparison table per paper case, the same without the unmatched disturbance, the
best per criterion, and a plain-words account of who wins what and why. The sentence
templates are fixed; every number and every comparative in them comes from the
results. :func:`comparison_section` returns the Markdown."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from baselines.simulate import BatchRecord
from crane_gym import metrics
from crane_gym.actuator import DEFAULT_MAX_FORCE

from .collect import CASE_LABELS, CASES, LABELS, NAMES, TARGET, Results
from .formatting import eig_text, fmt, secs, table
from .runs import settling_band
from .variants import CLASSICAL, COMPARED, Variant

#: "No sliding variable" in a table cell.
NO_XI = "—"
#: Columns of the comparison tables: ``(metric key, header, digits)``.
COLUMNS = (
    ("settling_time", "settling [s]", 3),
    ("first_arrival", "first arrival [s]", 3),
    ("peak_force", "peak abs(F) [N]", 4),
    ("force_total_variation", "TV(F) [N]", 4),
    *(
        (f"{kind}_{sig}", f"{kind.upper()} {short}", 3)
        for sig, short in (
            ("position", "e"),
            ("hook", "th_h"),
            ("payload", "th_p"),
            ("force", "F"),
            ("xi", "xi"),
        )
        for kind in ("mae", "mse")
    ),
)
#: Columns of the table without the unmatched disturbance.
ABLATION_COLUMNS = (
    ("settling_time", "settling [s]", 3),
    ("final_position_error", "final abs(e) [m]", 3),
    ("residual_payload", "residual th_p [rad]", 3),
    ("force_total_variation", "TV(F) [N]", 4),
    ("mae_position", "MAE e", 3),
)


class Row(NamedTuple):
    """One controller of the comparison: its seed-0 metrics, the other seeds' and the
    seed-0 run."""

    label: str
    has_xi: bool
    seed0: dict
    others: list[dict]
    record: BatchRecord


# The rows --------------------------------------------------------------------------------------
def paper_rows(data: Results, case: str) -> list[Row]:
    """The paper's three with Table 3's F: the ``DPCraneEnv`` runs and the other seeds."""
    rows = []
    for n in NAMES:
        others = [r[(case, n)] for r in data.per_seed]
        rows.append(Row(LABELS[n], True, data.res[(case, n)], others, data.runs[(case, n)]))
    return rows


def variant_row(data: Results, v: Variant, case: str, unmatched: bool = True) -> Row:
    batch = data.variants[(v.key, unmatched)]
    return Row(v.label, v.has_xi, batch.seed0(case), batch.others(case), batch.records[(case, 1.0)])


def comparison_rows(data: Results, case: str) -> list[Row]:
    return [*paper_rows(data, case), *(variant_row(data, v, case) for v in COMPARED)]


def ablation_rows(data: Results, case: str) -> list[Row]:
    paper = [
        Row(LABELS[n], True, data.abl[(case, n)], [], data.ablation_runs[(case, n)]) for n in NAMES
    ]
    return [*paper, *(variant_row(data, v, case, unmatched=False) for v in COMPARED)]


# Tables ----------------------------------------------------------------------------------------
#: The final stretch [s] over which a steady offset is averaged (longer than the
#: slowest period of the matched disturbance, 2 pi s).
OFFSET_WINDOW = 10.0


def _best(rows: list[Row], key: str) -> float | None:
    values = [r.seed0[key] for r in rows if r.has_xi or not key.endswith("_xi")]
    finite = [v for v in values if math.isfinite(v)]
    return min(finite) if finite else None


def _cell(row: Row, key: str, digits: int, best: float | None) -> str:
    if key.endswith("_xi") and not row.has_xi:
        return NO_XI
    text = fmt(row.seed0[key], digits)
    return f"**{text}**" if best is not None and row.seed0[key] == best else text


def settled_count(row: Row) -> str:
    settled = sum(math.isfinite(m["settling_time"]) for m in row.others)
    return f"{settled}/{len(row.others)}"


def metrics_table(rows: list[Row], columns, with_seeds: bool) -> str:
    best = {key: _best(rows, key) for key, _, _ in columns}
    head = ["controller", *(label for _, label, _ in columns)]
    if with_seeds:
        head.insert(3, "settled, other seeds")
    body = []
    for r in rows:
        cells = [r.label, *(_cell(r, key, digits, best[key]) for key, _, digits in columns)]
        if with_seeds:
            cells.insert(3, settled_count(r))
        body.append(cells)
    return table(head, body)


def winners_table(data: Results) -> str:
    """The lowest value of each criterion per case, with its controller."""
    per_case = {case: comparison_rows(data, case) for case in CASES}
    body = []
    for key, label, digits in COLUMNS:
        cells = [label]
        for case in CASES:
            rows = per_case[case]
            best = _best(rows, key)
            winners = [r.label for r in rows if best is not None and r.seed0[key] == best]
            cells.append(f"{', '.join(winners)} ({fmt(best, digits)})" if winners else "none")
        body.append(cells)
    return table(["criterion (lowest wins)", *CASES], body)


# The designs -------------------------------------------------------------------------------------
def designs(data: Results) -> str:
    fx = data.variant_facts
    K, poles = fx["K"], fx["poles"]
    F_designed = fx["surfaces"]["designed"][0]
    modes = "; ".join(
        f"omega = {m.frequency:.4g} rad/s, zeta = {m.damping:.3g}" for m in fx["shaper_modes"]
    )
    return "\n".join(
        [
            "* NSSTC-ISM (designed F): Table 3's law, Gamma and lambdas with `F` = "
            f"{_vector(F_designed)}, the LQR gain below (`baselines.designed_surface`).",
            f"* LQR: `u = -K e`, K = {_vector(K['lqr'])}; poles {eig_text(poles['lqr'])}.",
            f"* LQI: LQR with integral action on the cart error, K = {_vector(K['lqi'])}, "
            f"k_i = {fx['integral_gain']:.4g}; poles {eig_text(poles['lqi'])}.",
            f"* PD: cart only, kp = {K['pd'][0]:.4g}, kd = {K['pd'][1]:.4g}, no sway feedback; "
            f"poles {eig_text(poles['pd'])}.",
            f"* ZVD: the PD loop tracking a two-mode ZVD-shaped reference ({modes}; "
            f"impulses over {fx['shaper_span']:.3g} s).\n",
        ]
    )


def _vector(values) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


# In plain words -----------------------------------------------------------------------------------
def _row(rows: list[Row], label: str) -> Row:
    return next(r for r in rows if r.label == label)


def _labels() -> dict[str, str]:
    out = {v.key: v.label for v in COMPARED}
    out.update({n: LABELS[n] for n in NAMES})
    return out


def times_lower(a: float, b: float) -> str:
    """``a`` against ``b`` in words: "3.2x lower", "1.5x higher" or "the same"."""
    if a == b:
        return "the same"
    if a <= 0 or b <= 0:
        return "lower" if a < b else "higher"
    return f"{b / a:.2g}x lower" if a < b else f"{a / b:.2g}x higher"


def mean_over_seeds(row: Row, key: str) -> float:
    """Mean of a finite metric over seed 0 and the other seeds."""
    return float(np.mean([row.seed0[key], *(m[key] for m in row.others)]))


def _family_and_f(data: Results) -> str:
    lab = _labels()
    rows = comparison_rows(data, "zero")
    designed, lqr, table3 = (_row(rows, lab[k]) for k in ("nsstc-designed", "lqr", "nsstc"))
    slow = min(-float(s.real) for s in data.variant_facts["surfaces"]["table3"][1])
    key = "mae_position"
    gap = abs(designed.seed0[key] / lqr.seed0[key] - 1.0)
    return (
        f"* **F sets the paper family's motion.** {designed.label} shares its `F` with LQR's "
        f"`K`, and moves like it: position MAE {fmt(designed.seed0[key])} vs "
        f"{fmt(lqr.seed0[key])} m from the zero state ({gap:.1%} apart), payload MAE "
        f"{fmt(designed.seed0['mae_payload'])} vs {fmt(lqr.seed0['mae_payload'])} rad. "
        f"With Table 3's `F` the same law's position MAE is {fmt(table3.seed0[key])} m "
        f"({times_lower(table3.seed0[key], designed.seed0[key])} than with the designed F): "
        f"`A_lin - B0 F` keeps a mode decaying as exp(-{slow:.3g} t) (time constant "
        f"{1 / slow:.2g} s), and the switching law only holds the error on that surface."
    )


def steady_offset(rec: BatchRecord) -> float:
    """Mean position error [m] over the final :data:`OFFSET_WINDOW` seconds of a run."""
    n = int(rec.end[0])
    t, e = rec.t[:n], rec.state[0, :n, 0] - rec.target_of(0)
    return float(np.mean(e[t >= t[-1] - OFFSET_WINDOW]))


def _constant_force(data: Results) -> str:
    fx, lab = data.variant_facts, _labels()
    dbar = fx["matched_mean"]
    keys = ("lqr", "pd", "zvd", "lqi", "nsstc-designed")
    abl = {case: ablation_rows(data, case) for case in CASES}
    offset = {k: steady_offset(_row(abl["zero"], lab[k]).record) for k in keys}
    predicted = {k: dbar / fx["K"][k][0] for k in ("lqr", "pd")}
    bands = {case: settling_band(CASES[case][0]) for case in CASES}
    never = [
        lab[k]
        for k in ("lqr", "pd", "zvd")
        if math.isinf(_row(abl["nonzero"], lab[k]).seed0["settling_time"])
    ]
    return (
        f"* **A constant force on the cart.** The matched disturbance averages {dbar:.3g} N "
        f"over the run (friction vanishes at rest). Against it a proportional law stops where "
        f"`K_x e_x` balances it, e_x = d/K_x: {predicted['lqr']:.2g} m for LQR and "
        f"{predicted['pd']:.2g} m for PD and ZVD; without the unmatched disturbance their mean "
        f"errors over the final {OFFSET_WINDOW:g} s are {offset['lqr']:.2g}, "
        f"{offset['pd']:.2g} and {offset['zvd']:.2g} m (zero state), against a "
        f"{metrics.SETTLING_FRACTION:.0%} band of {bands['zero']:.3g} m (zero state) and "
        f"{bands['nonzero']:.3g} m (X0)"
        + (f", so from X0 {', '.join(never)} never settle" if never else "")
        + f". LQI's integral and the sliding-mode laws' matched rejection remove it: "
        f"{offset['lqi']:.1g} m (LQI), {offset['nsstc-designed']:.1g} m "
        f"({lab['nsstc-designed']})."
    )


def _integral_action(data: Results) -> str:
    lab, K = _labels(), data.variant_facts["K"]
    keys = ("lqi", "lqr", "nsstc-designed", "nsstc")
    with_d = {k: _row(comparison_rows(data, "zero"), lab[k]) for k in keys}
    without = {k: _row(ablation_rows(data, "zero"), lab[k]) for k in keys}
    residual = {k: mean_over_seeds(with_d[k], "residual_position") for k in keys}
    best = min(residual, key=residual.get)
    return (
        "* **LQI's integral action vs the unmatched disturbance.** The random accelerations "
        "keep pushing the cart about; the final-2-s position error (max abs(e), mean over "
        "seed 0 and the other seeds, zero state) is "
        + ", ".join(
            f"{fmt(residual[k])} m for {lab[k]} "
            f"({fmt(without[k].seed0['residual_position'])} m without the unmatched disturbance)"
            for k in keys
        )
        + f": {lab[best]} holds the cart closest"
        + (
            f", with its integral and a stiffer position gain (K_x = {K['lqi'][0]:.4g} vs "
            f"LQR's {K['lqr'][0]:.4g} N/m, which the designed surface shares)"
            if best == "lqi"
            else ""
        )
        + ". Settled on the other seeds: "
        + ", ".join(f"{lab[k]} {settled_count(with_d[k])}" for k in keys)
        + "."
    )


def _shaping(data: Results) -> str:
    lab = _labels()
    with_d = {case: comparison_rows(data, case) for case in CASES}
    without = {case: ablation_rows(data, case) for case in CASES}
    zvd, pd = (_row(with_d["zero"], lab[k]) for k in ("zvd", "pd"))
    zvd1, pd1 = (_row(with_d["nonzero"], lab[k]) for k in ("zvd", "pd"))
    zvd_abl = _row(without["zero"], lab["zvd"])
    lqr = _row(with_d["zero"], lab["lqr"])
    span = data.variant_facts["shaper_span"]
    peak_z, peak_p = zvd.seed0["peak_payload"], pd.seed0["peak_payload"]
    res = {r.label: r.seed0["residual_payload"] for r in (zvd, pd, lqr)}
    return (
        "* **ZVD's shaping vs sway.** ZVD is PD tracking a shaped reference: from the zero "
        f"state its peak payload sway is {fmt(peak_z)} rad vs PD's {fmt(peak_p)} "
        f"({times_lower(peak_z, peak_p)}), at the price of time: "
        f"first arrival {secs(zvd.seed0['first_arrival'])} vs {secs(pd.seed0['first_arrival'])} "
        f"(the shaper spreads the step over {span:.3g} s). It shapes only the reference: from X0 "
        f"(payload sway {CASES['nonzero'][4]:g} rad at the start) its peak is "
        f"{fmt(zvd1.seed0['peak_payload'])} rad vs PD's {fmt(pd1.seed0['peak_payload'])}, "
        "and with no sway feedback the sway the "
        "unmatched disturbance excites stays: ZVD's residual payload sway (final 2 s) is "
        f"{fmt(res[zvd.label])} rad with vs {fmt(zvd_abl.seed0['residual_payload'])} rad "
        f"without it, PD's {fmt(res[pd.label])} rad, LQR's (sway feedback) "
        f"{fmt(res[lqr.label])} rad."
    )


def _effort(data: Results) -> str:
    lab, fx = _labels(), data.variant_facts
    rows = comparison_rows(data, "zero")
    tv = {r.label: r.seed0["force_total_variation"] for r in rows}
    sliding = [tv[r.label] for r in rows if r.has_xi]
    classical = [tv[lab[v.key]] for v in CLASSICAL]
    at_limit = [r.label for r in rows if r.seed0["peak_force"] >= DEFAULT_MAX_FORCE - 1e-9]
    start = {k: abs(fx["K"][k][0] * (CASES["zero"][0] - TARGET)) for k in ("lqr", "lqi", "pd")}
    peaks = {lab[k]: _row(rows, lab[k]).seed0["peak_force"] for k in ("lqi", "zvd")}
    return (
        "* **Effort.** The sliding-mode laws turn the random kicks into force variation: "
        f"TV(F) {fmt(min(sliding), 4)}-{fmt(max(sliding), 4)} N from the zero state, the "
        f"classical ones {fmt(min(classical), 4)}-{fmt(max(classical), 4)} N. A 1 m step "
        "asks `K_x e_x(0)` = "
        + ", ".join(f"{v:.4g} N ({lab[k]})" for k, v in start.items())
        + " at once"
        + (
            f"; {', '.join(at_limit)} reach the {DEFAULT_MAX_FORCE:g} N actuator limit"
            if at_limit
            else ""
        )
        + ". "
        + ", ".join(f"{k} peaks at {v:.4g} N" for k, v in peaks.items())
        + " (LQI's bumpless start moves the set point through the integrator, ZVD's shaper "
        "splits the step)."
    )


def summary(data: Results) -> str:
    return "\n".join(
        [
            "### Who wins what, and why\n",
            "Lowest value of each criterion (seed 0, full run, paper's disturbances):\n",
            winners_table(data) + "\n",
            _family_and_f(data),
            _constant_force(data),
            _integral_action(data),
            _shaping(data),
            _effort(data),
            "",
        ]
    )


def comparison_section(data: Results) -> list[str]:
    s = data.settings
    lines = [
        "## The paper's controllers next to classical ones\n",
        "ISMC, MSTC-ISM and NSSTC-ISM with Table 3's F (the `DPCraneEnv` runs above) next to "
        "NSSTC-ISM on the designed surface and the classical baselines of `baselines`, "
        "designed on the nominal Table 2 model at run time:\n",
        designs(data),
        f"Seed 0, full {s.duration:g} s run; the added rows come from the batched simulator, "
        f"which agrees with `DPCraneEnv` to {data.variant_agreement:.1e} for every added "
        f"controller (max state difference over the first "
        f"{min(2.0, s.duration):g} s). 'settled, other seeds' counts the seeds "
        f"{s.seeds[0]}-{s.seeds[-1]} on which the run settles. Lowest per column in bold; "
        f"{NO_XI}: no sliding variable. Responses: `figures/classical_response_zero.png`, "
        "`figures/classical_response_nonzero.png`.\n",
    ]
    for case in CASES:
        lines += [
            f"### {CASE_LABELS[case]}\n",
            metrics_table(comparison_rows(data, case), COLUMNS, with_seeds=True) + "\n",
        ]
    lines.append("### Without the unmatched disturbance (seed 0)\n")
    for case in CASES:
        lines += [
            f"{CASE_LABELS[case]}:\n",
            metrics_table(ablation_rows(data, case), ABLATION_COLUMNS, with_seeds=False) + "\n",
        ]
    lines.append(summary(data))
    return ["\n".join(lines)]
