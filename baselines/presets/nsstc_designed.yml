# NSSTC-ISM with Table 3's gains on the LQR-designed surface (baselines.design):
# python -m agents.benchmark --policies nsstc-designed=nsstc@baselines/presets/nsstc_designed.yml
baseline: nsstc
controller_kwargs:
  surface: designed
