"""``python -m baselines``: the gains, poles and shapers of the classical presets and
of the designed sliding surface on Table 2 (the numbers their docstrings quote)."""

from .design import design_report

print(design_report())
