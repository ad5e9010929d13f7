"""Docs generators that sit above the library: each tool runs crane-gym through its
public API and writes a page under ``docs/`` (``python -m tools.reproduction``,
``python -m tools.scenario_docs``). Nothing in ``crane_gym``, ``baselines`` or
``agents`` imports from here."""
