"""The paper reproduction (Shehu & Li, Sect. 4): ``python -m tools.reproduction`` runs
ISMC, MSTC-ISM and NSSTC-ISM on the paper's two cases and writes
``docs/REPRODUCTION.md`` with its figures. ``collect`` runs the simulations into
:class:`baselines.simulate.BatchRecord` records and metrics, ``claims`` turns them into
paper claim -> measured -> holds, ``figures`` draws them and ``report`` writes the page."""
