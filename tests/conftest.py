"""Shared test setup: headless rendering and plotting, before anything imports pygame."""

import os

# setdefault: a developer who wants to watch a real window can still override these.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from hypothesis import settings

# CI must not be flaky: there the property tests replay a fixed set of examples.
# Locally they keep exploring (and store any failure in .hypothesis/ for replay).
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
