"""Shared test setup: headless rendering and plotting, before anything imports pygame."""

import os

# setdefault: a developer who wants to watch a real window can still override these.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
