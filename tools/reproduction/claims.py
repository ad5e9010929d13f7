"""The paper's claims as checks on measured numbers: each claim of Sect. 4 (settling
in about 4 s / 7 s, ISMC chatters while the others don't, NSSTC needs less effort,
suppresses the sliding-variable overshoot and has the lowest MAE/MSE) is a boolean on
one set of metrics (:func:`claim_checks`), and :func:`paper_claims` turns the results
into rows claim -> measured -> holds, with the count of other seeds on which it holds;
:func:`surface_claims` does the same for any other results of the three controllers
(the designed surface).
The thresholds that read the paper's words are the module constants below."""

from __future__ import annotations

from dataclasses import dataclass

from crane_gym import metrics

from .collect import CASES, NAMES, Results

#: Paper claims: "about 4 s" / "about 7 s"; "about" is read as within +-25 %.
CLAIMED_SETTLING = {"zero": 4.0, "nonzero": 7.0}
ABOUT = 0.25
#: "ISMC chatters while the others don't": its total variation is 5x theirs or more.
CHATTER_RATIO = 5.0
#: A peak or overshoot is "lower" only if it is lower by more than 1 %.
MARGIN = 0.01
#: The settling band, as text.
BAND = f"{metrics.SETTLING_FRACTION:.0%}"
#: How the claims name the starting states.
CASE_SHORT = {"zero": "zero state", "nonzero": "X0"}


@dataclass(frozen=True)
class Measured:
    """One metric of the three controllers, as the claims table shows it."""

    values: dict[str, float]  # controller name -> value
    digits: int = 3
    unit: str = ""
    label: str = ""  # shown before the values when a claim has several groups


@dataclass(frozen=True)
class Claim:
    text: str
    measured: tuple[Measured, ...]
    holds: bool  # on seed 0
    seed_hits: int | None  # on how many other seeds it holds; None: not counted
    check: str | None = None  # its key in claim_checks (None: not one of them)


def about(value: float, claimed: float) -> bool:
    return abs(value - claimed) <= ABOUT * claimed


def lowest(values: dict[str, float]) -> str:
    return min(values, key=values.get)


def claim_checks(res: dict) -> dict[str, bool]:
    """Each paper claim as a boolean on one set of results ``res[(case, name)]``."""
    out = {}
    for case in CASES:
        settle = [res[(case, n)]["settling_time"] for n in NAMES]
        arrive = [res[(case, n)]["first_arrival"] for n in NAMES]
        out[f"settling_{case}"] = all(about(s, CLAIMED_SETTLING[case]) for s in settle)
        out[f"arrival_{case}"] = all(about(s, CLAIMED_SETTLING[case]) for s in arrive)
        tv = {n: res[(case, n)]["force_total_variation"] for n in NAMES}
        out[f"chatter_{case}"] = tv["ismc"] >= CHATTER_RATIO * max(tv["mstc"], tv["nsstc"])
        pk = {n: res[(case, n)]["peak_force"] for n in NAMES}
        out[f"effort_{case}"] = pk["nsstc"] < (1 - MARGIN) * pk["mstc"]
        xi = {n: res[(case, n)]["peak_xi"] for n in NAMES}
        out[f"xi_{case}"] = xi["nsstc"] < (1 - MARGIN) * xi["mstc"]
        out[f"error_{case}"] = all(
            lowest({n: res[(case, n)][f"{kind}_{sig}"] for n in NAMES}) == "nsstc"
            for sig in ("force", "xi")
            for kind in ("mae", "mse")
        )
    return out


def seed_hits(per_seed: list[dict], checks: dict[str, bool]) -> dict[str, int]:
    """On how many of the other seeds' results ``per_seed`` each check holds."""
    found = [claim_checks(r) for r in per_seed]
    return {k: sum(ok[k] for ok in found) for k in checks}


class _ClaimTable:
    """The rows of one claim family at a time, over one set of results ``res`` (seed 0)
    and ``per_seed`` (the other seeds); with ``ablation`` results, the chattering
    claims get a row for them too."""

    def __init__(self, res: dict, per_seed: list[dict], ablation: dict | None = None):
        self.res = res
        self.checks = claim_checks(res)
        self.ablation = ablation
        self.hits = seed_hits(per_seed, self.checks)

    def of(self, case, key, digits=3, unit="", label="", res=None) -> Measured:
        res = self.res if res is None else res
        return Measured({n: res[(case, n)][key] for n in NAMES}, digits, unit, label)

    def claim(self, text, check, *measured) -> Claim:
        return Claim(text, measured, self.checks[check], self.hits[check], check)

    def settling(self, case) -> list[Claim]:
        about_text = f"~{CLAIMED_SETTLING[case]:g} s from {CASE_SHORT[case]}"
        return [
            self.claim(
                f"cart tracks 1 m in {about_text} ({BAND} settling, stays)",
                f"settling_{case}",
                self.of(case, "settling_time", unit=" s"),
            ),
            self.claim(
                f"same, read as first arrival in the {BAND} band",
                f"arrival_{case}",
                self.of(case, "first_arrival", unit=" s"),
            ),
        ]

    def chatter(self, case) -> list[Claim]:
        rows = [
            self.claim(
                f"ISMC chatters, MSTC/NSSTC don't ({case}; total variation of F)",
                f"chatter_{case}",
                self.of(case, "force_total_variation", 4, " N"),
            )
        ]
        if self.ablation is not None:
            rows.append(
                Claim(
                    f"same without the unmatched disturbance (ablation, {case})",
                    (self.of(case, "force_total_variation", 4, " N", res=self.ablation),),
                    claim_checks(self.ablation)[f"chatter_{case}"],
                    None,
                )
            )
        return rows

    def effort(self, case) -> Claim:
        return self.claim(
            f"NSSTC peak control effort below MSTC's ({case})",
            f"effort_{case}",
            self.of(case, "peak_force", 4, " N"),
        )

    def overshoot(self, case) -> Claim:
        return self.claim(
            f"NSSTC suppresses the sliding-variable overshoot ({case}; peak abs(xi))",
            f"xi_{case}",
            self.of(case, "peak_xi"),
        )

    def errors(self, case) -> Claim:
        return self.claim(
            f"NSSTC has the lowest MAE and MSE of force and xi ({case})",
            f"error_{case}",
            self.of(case, "mae_force", label="MAE F"),
            self.of(case, "mae_xi", label="MAE xi"),
        )


def _rows(table: _ClaimTable) -> list[Claim]:
    rows = [row for case in CASES for row in table.settling(case)]
    rows += [row for case in CASES for row in table.chatter(case)]
    rows += [table.effort(case) for case in CASES]
    rows += [table.overshoot(case) for case in CASES]
    rows += [table.errors(case) for case in CASES]
    return rows


def paper_claims(data: Results) -> list[Claim]:
    """The claims table: every claim with what was measured and whether it holds."""
    return _rows(_ClaimTable(data.res, data.per_seed, data.abl))


def surface_claims(res: dict, per_seed: list[dict]) -> list[Claim]:
    """The same claims on any results of the three controllers (``res[(case, name)]``
    for seed 0, ``per_seed`` for the others), without the ablation rows."""
    return _rows(_ClaimTable(res, per_seed))
