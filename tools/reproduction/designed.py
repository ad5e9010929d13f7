"""The report section that re-checks every claim with the designed surface
(``surface="designed"`` for ISMC, MSTC-ISM and NSSTC-ISM), with the paper's
disturbances and with the unmatched one ablated: why ``F`` sets the motion (the
eigenvalues of ``A_lin - B0 F`` for both gains, NSSTC with its lambdas scaled), the
claims table, censoring-aware settling over the other seeds (Kaplan-Meier) and a
plain-words summary. Every number comes from the results. :func:`designed_section`
returns the Markdown."""

from __future__ import annotations

import math

from agents.stats import settling_survival
from crane_gym.actuator import DEFAULT_MAX_FORCE

from .claims import ABOUT, CASE_SHORT, CLAIMED_SETTLING, Claim, claim_checks, surface_claims
from .collect import CASES, LABELS, NAMES, Results
from .formatting import eig_text, fmt, measured_text, secs, table, verdict
from .runs import settling_band
from .variants import DESIGNED, LAMBDA_SCALES, LAMBDAS, TABLE3_NSSTC_VARIANT

#: How the two disturbance settings are named in the tables.
SETTINGS = {True: "paper's", False: "unmatched ablated"}
SURFACE_NAMES = {"table3": "Table 3", "designed": "designed"}


# The data -----------------------------------------------------------------------------------------
def designed_results(data: Results, unmatched: bool) -> tuple[dict, list[dict]]:
    """``res[(case, name)]`` of seed 0 and the other seeds' ``per_seed`` list for the
    paper's three on the designed surface."""
    batches = {v.controller: data.variants[(v.key, unmatched)] for v in DESIGNED}
    res = {(case, n): b.seed0(case) for n, b in batches.items() for case in CASES}
    per_seed = [
        {(case, n): b.others(case)[i] for n, b in batches.items() for case in CASES}
        for i in range(len(data.settings.seeds))
    ]
    return res, per_seed


def nsstc_batch(data: Results, surface: str, unmatched: bool = False):
    key = TABLE3_NSSTC_VARIANT.key if surface == "table3" else f"nsstc-{surface}"
    return data.variants[(key, unmatched)]


def _vector(values) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def _slowest(eigs) -> float:
    return min(-float(s.real) for s in eigs)


# Why F sets the motion ----------------------------------------------------------------------------
def eigen_table(data: Results) -> str:
    rows = []
    for surface, (F, eigs) in data.variant_facts["surfaces"].items():
        slow = _slowest(eigs)
        rows.append(
            [SURFACE_NAMES[surface], _vector(F), eig_text(eigs), f"{slow:.3g}", f"{1 / slow:.2g}"]
        )
    head = ["F", "gains", "eig(A_lin - B0 F)", "slowest decay [1/s]", "time constant [s]"]
    return table(head, rows)


def lambda_scales() -> tuple[float, ...]:
    return tuple(sorted((1.0, *LAMBDA_SCALES)))


def lambda_table(data: Results) -> str:
    rows = []
    for surface in SURFACE_NAMES:
        batch = nsstc_batch(data, surface)
        for scale in lambda_scales():
            m = {case: batch.seed0(case, scale) for case in CASES}
            rows.append(
                [SURFACE_NAMES[surface], f"{scale:g}"]
                + [secs(m[c]["settling_time"]) for c in CASES]
                + [secs(m[c]["first_arrival"]) for c in CASES]
                + [fmt(m["zero"]["peak_xi"]), fmt(m["zero"]["force_total_variation"], 4)]
            )
    head = ["F", "lambdas x"]
    head += [f"settling, {c}" for c in CASES] + [f"first arrival, {c}" for c in CASES]
    head += ["peak abs(xi), zero", "TV(F), zero [N]"]
    return table(head, rows)


def _settling(data: Results, surface: str, case: str, scale: float = 1.0) -> float:
    return nsstc_batch(data, surface).seed0(case, scale)["settling_time"]


def spread_text(times) -> str:
    """How far apart settling times are, in words (``inf``: never settles)."""
    finite = [t for t in times if math.isfinite(t)]
    if len(finite) == len(times):
        return f"{max(times) - min(times):.2g} s"
    if not finite:
        return "nothing (it never settles)"
    return f"between {min(finite):.3g} s and never"


def lambda_sentence(data: Results) -> str:
    scales = lambda_scales()
    spread = {
        surface: "; ".join(
            f"{spread_text([_settling(data, surface, c, k) for k in scales])} ({c})" for c in CASES
        )
        for surface in SURFACE_NAMES
    }
    moved = "; ".join(
        f"{secs(_settling(data, 'table3', c))} to {secs(_settling(data, 'designed', c))} ({c})"
        for c in CASES
    )
    return (
        f"Scaling all four lambdas ({', '.join(LAMBDAS)}) by {scales[0]:g}-{scales[-1]:g}x "
        f"moves NSSTC's 2 % settling by {spread['table3']} with Table 3's F and by "
        f"{spread['designed']} with the designed F; replacing Table 3's F by the designed one "
        f"moves it from {moved}. `Gamma` only picks which combination of the uncertainty the "
        "switching term rejects, the lambdas how hard; on the surface the error follows "
        "`A_lin - B0 F`. See `figures/designed_lambda_settling.png`, and "
        "`figures/designed_states_zero.png`, `figures/designed_effort_zero.png` for the "
        "three laws on the designed surface.\n"
    )


# Claims -------------------------------------------------------------------------------------------
def claim_rows(data: Results) -> list[tuple[Claim, Claim]]:
    """Each claim on the designed surface: with the paper's disturbances, and ablated."""
    with_d = surface_claims(*designed_results(data, True))
    ablated = surface_claims(*designed_results(data, False))
    return list(zip(with_d, ablated))


def claims_table(data: Results) -> str:
    n = len(data.settings.seeds)
    rows = [
        [
            c.text,
            measured_text(c),
            verdict(c.holds, c.seed_hits, n),
            measured_text(a),
            verdict(a.holds, a.seed_hits, n),
        ]
        for c, a in claim_rows(data)
    ]
    head = [
        "paper claim",
        "paper's disturbances: measured (seed 0)",
        "holds?",
        "unmatched ablated: measured (seed 0)",
        "holds?",
    ]
    return table(head, rows)


# Settling over the other seeds --------------------------------------------------------------------
def survival_groups(data: Results):
    """``(case, setting, surface, controller label, settling times)`` of every group of
    other-seed runs: the designed surface in both settings, Table 3's with the paper's
    disturbances (the claims' seeds) and Table 3's NSSTC ablated."""
    for case in CASES:
        for unmatched in (True, False):
            if unmatched:
                for n in NAMES:
                    times = [r[(case, n)]["settling_time"] for r in data.per_seed]
                    yield case, SETTINGS[unmatched], "Table 3", LABELS[n], times
            else:
                batch = nsstc_batch(data, "table3")
                times = [m["settling_time"] for m in batch.others(case)]
                yield case, SETTINGS[unmatched], "Table 3", LABELS["nsstc"], times
            for v in DESIGNED:
                batch = data.variants[(v.key, unmatched)]
                times = [m["settling_time"] for m in batch.others(case)]
                yield case, SETTINGS[unmatched], "designed", LABELS[v.controller], times


def survival_table(data: Results) -> str:
    horizon = data.settings.duration
    rows = []
    for case, setting, surface, label, times in survival_groups(data):
        s = settling_survival(times, horizon)
        median = "not reached" if s.median is None else f"{s.median:.3g}"
        rows.append(
            [case, setting, surface, label, f"{s.events}/{s.n}", median, f"{s.restricted_mean:.3g}"]
        )
    head = [
        "case",
        "disturbances",
        "F",
        "controller",
        "settled",
        "KM median [s]",
        f"restricted mean to {horizon:g} s [s]",
    ]
    return table(head, rows)


# In plain words -----------------------------------------------------------------------------------
def _holds(ok: bool) -> str:
    return "holds" if ok else "does not hold"


def _settling_words(data: Results) -> str:
    abl, _ = designed_results(data, False)
    checks = claim_checks(abl)
    table3 = nsstc_batch(data, "table3")
    parts = []
    for case in CASES:
        times = ", ".join(f"{LABELS[n]} {secs(abl[(case, n)]['settling_time'])}" for n in NAMES)
        parts.append(
            f"from {CASE_SHORT[case]}: {times}; the claimed about "
            f"{CLAIMED_SETTLING[case]:g} s (±{ABOUT:.0%}) {_holds(checks[f'settling_{case}'])}, "
            f"against {secs(table3.seed0(case)['settling_time'])} for NSSTC with Table 3's F"
        )
    return (
        "* **Settling without the unmatched disturbance.** With the designed F the 2 % "
        "settling is, " + "; ".join(parts) + "."
    )


def _wander_words(data: Results) -> str:
    res, per_seed = designed_results(data, True)
    n_other = len(per_seed)
    band = settling_band(CASES["zero"][0])
    residual = max(r[("zero", "nsstc")]["residual_position"] for r in (res, *per_seed))
    settled = sum(math.isfinite(r[("zero", "nsstc")]["settling_time"]) for r in per_seed)
    s = settling_survival(
        [r[("zero", "nsstc")]["settling_time"] for r in per_seed], data.settings.duration
    )
    median = "not reached" if s.median is None else f"{s.median:.3g} s"
    return (
        "* **With the paper's disturbances** the unmatched accelerations make the cart wander "
        "about the target: NSSTC's final-2-s position error reaches "
        f"{residual:.2g} m (zero state, seeds 0-{data.settings.seeds[-1]}) against a "
        f"{band:.3g} m band, so it stays inside the band only late, if at all: "
        f"{settled}/{n_other} other seeds settle (Kaplan-Meier median {median}, restricted "
        f"mean {s.restricted_mean:.3g} s of {data.settings.duration:g})." + _seed_independence(data)
    )


def _seed_independence(data: Results) -> str:
    """A sentence if the ablated runs are the same on every seed (nothing random left)."""
    ablated = [data.variants[(v.key, False)] for v in DESIGNED]
    same = all(
        len({m["settling_time"] for m in (b.seed0(case), *b.others(case))}) == 1
        for b in ablated
        for case in CASES
    )
    return (
        " Without the unmatched disturbance nothing random is left: every seed settles at "
        "the same time."
        if same
        else ""
    )


def _changed(before: dict, after: list[Claim]) -> list[str]:
    """The claims whose verdict differs from ``before`` (a ``claim_checks`` dict)."""
    return [claim.text for claim in after if claim.holds != before[claim.check]]


def _verdict_words(data: Results) -> str:
    rows = claim_rows(data)
    with_d = _changed(claim_checks(data.res), [c for c, _ in rows])
    ablated = _changed(claim_checks(data.abl), [a for _, a in rows])
    table3 = sum(c.holds for c in surface_claims(data.res, data.per_seed))

    def listed(texts):
        return "; ".join(f"'{t}'" for t in texts) if texts else "none"

    holds = {u: sum(c.holds for c in surface_claims(*designed_results(data, u))) for u in SETTINGS}
    return (
        f"* **Verdicts (seed 0).** Of the {len(rows)} claims, {holds[True]} hold with the "
        f"designed F and the paper's disturbances ({table3} with Table 3's F) and "
        f"{holds[False]} with the designed F and the unmatched disturbance ablated. Changed by "
        f"the designed F, paper's disturbances: {listed(with_d)}; unmatched ablated "
        f"(against Table 3's F ablated): {listed(ablated)}."
    )


def _effort_words(data: Results) -> str:
    F = data.variant_facts["surfaces"]["designed"][0]
    res, _ = designed_results(data, True)
    peaks = ", ".join(f"{LABELS[n]} {res[('zero', n)]['peak_force']:.4g} N" for n in NAMES)
    at_limit = all(res[("zero", n)]["peak_force"] >= DEFAULT_MAX_FORCE - 1e-9 for n in NAMES)
    return (
        f"* **Peak effort.** From the zero state `u_eq(0) = -F e(0)` = {F[0]:.4g} N with the "
        f"designed F (xi(0) = w(0) = 0 for every law), and the peaks are {peaks}"
        + (
            f": all at the {DEFAULT_MAX_FORCE:g} N actuator limit, so no law can peak lower."
            if at_limit
            else "."
        )
    )


def summary(data: Results) -> str:
    return "\n".join(
        [
            "### In plain words\n",
            _settling_words(data),
            _wander_words(data),
            _verdict_words(data),
            _effort_words(data),
            "",
        ]
    )


def designed_section(data: Results) -> list[str]:
    s, fx = data.settings, data.variant_facts
    F = fx["surfaces"]["designed"][0]
    lines = [
        '## The claims with the designed surface (`surface="designed"`)\n',
        '`make_controller(name, surface="designed")` keeps Table 3\'s Gamma, lambdas, theta '
        "and gamma and replaces F by the LQR gain on the nominal linearisation `(A_lin, B0)` "
        f"(the `lqr` preset's weights): F = {_vector(F)}. ISMC, MSTC-ISM and NSSTC-ISM on it, "
        f"batched on seeds 0-{s.seeds[-1]} of both cases, {s.duration:g} s, with the paper's "
        "disturbances and with the unmatched one ablated; verdicts on seed 0, counts over the "
        f"other seeds. abs(Gamma B(X)) stays >= {fx['designed_min_gamma_b']:.3f} along the "
        f"seed-0 runs (`Gamma B0` = {fx['designed_gamma_b0']:.3f}).\n",
        "### Why F, not Gamma or the lambdas, sets the motion\n",
        "On the surface the error obeys `e' ~ (A_lin - B0 F) e`:\n",
        eigen_table(data) + "\n",
        "NSSTC-ISM without the unmatched disturbance (seed 0), its four lambdas scaled together:\n",
        lambda_table(data) + "\n",
        lambda_sentence(data),
        "### Claims\n",
        claims_table(data) + "\n",
        "### Settling over the other seeds (Kaplan-Meier)\n",
        f"2 % settling on seeds {s.seeds[0]}-{s.seeds[-1]}; a run that never settles is "
        f"censored at the {s.duration:g} s horizon (`agents.stats.settling_survival`): how many "
        "settle, the Kaplan-Meier median ('not reached' when fewer than half settle) and the "
        "restricted mean up to the horizon (the area under the survival curve, in which a run "
        "that never settles counts the whole horizon).\n",
        survival_table(data) + "\n",
        summary(data),
    ]
    return ["\n".join(lines)]
