"""Shared test setup: headless rendering and plotting, before anything imports pygame,
and the Hypothesis profiles."""

import os

# setdefault: a developer who wants to watch a real window can still override these.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from hypothesis import HealthCheck, settings

# One search everywhere: the property tests' allowances are proven bounds, so a random
# example that fails is a bug, not flakiness, and CI searches as a developer does.
# print_blob: a failure prints the @reproduce_failure line that replays it.
settings.register_profile(
    "default",
    max_examples=40,
    derandomize=False,  # Hypothesis's own CI profile would replay fixed examples
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
# CI: the same search with no example database, so no run inherits another's state.
settings.register_profile("ci", settings.get_profile("default"), database=None)
# A harder search on demand: python -m pytest tests/test_properties.py --hypothesis-profile=thorough
settings.register_profile("thorough", settings.get_profile("default"), max_examples=2000)
settings.load_profile("ci" if os.environ.get("CI") else "default")
