"""Pygame drawing of the crane: rail, cart, both rope segments, hook, payload, target.

Imported lazily by the env, so pygame is only needed when rendering
(``pip install crane-gym[render]``).
"""

from __future__ import annotations

import math

import numpy as np

try:
    import pygame
    from pygame import gfxdraw
except ImportError as exc:  # pragma: no cover - depends on the optional extra
    raise ImportError(
        "rendering needs pygame: pip install 'crane-gym[render]' (or pip install pygame)"
    ) from exc

__all__ = ["CraneRenderer"]

_SKY = (245, 247, 250)
_RAIL = (90, 90, 100)
_CART = (40, 90, 160)
_ROPE = (30, 30, 30)
_HOOK = (200, 130, 30)
_PAYLOAD = (170, 50, 50)
_TARGET = (40, 150, 60)


class CraneRenderer:
    """Draws frames of a crane state; ``render_mode`` is ``"human"`` or ``"rgb_array"``."""

    def __init__(self, render_mode: str, fps: int, rail_limits, size=(800, 500)):
        self.render_mode = render_mode
        self.fps = fps
        self.width, self.height = size
        self.rail_limits = rail_limits
        span = rail_limits[1] - rail_limits[0]
        self.scale = (self.width - 80) / span  # pixels per metre
        self.rail_y = 70
        self._window = None
        self._clock = None
        self._font = None
        pygame.font.init()  # not pygame.init(): that opens audio, which servers lack
        if render_mode == "human":
            pygame.display.init()
            self._window = pygame.display.set_mode(size)
            pygame.display.set_caption("crane-gym: DPCrane")
            self._clock = pygame.time.Clock()
        self._surface = pygame.Surface(size)

    def _px(self, x_m: float, y_m: float) -> tuple[int, int]:
        """World (m, y up from the rail) to pixels."""
        x = 40 + (x_m - self.rail_limits[0]) * self.scale
        y = self.rail_y - y_m * self.scale
        return int(round(x)), int(round(y))

    def draw(self, state, target: float, params, time: float):
        x, _, th, _, tp, _ = (float(s) for s in state)
        # Keep the drawing readable when the ropes are longer than the window allows.
        rope_scale = min(
            1.0, (self.height - self.rail_y - 40) / self.scale / (params.L1 + params.L2)
        )
        L1, L2 = params.L1 * rope_scale, params.L2 * rope_scale
        hook = (x + L1 * math.sin(th), -L1 * math.cos(th))
        payload = (hook[0] + L2 * math.sin(tp), hook[1] - L2 * math.cos(tp))

        s = self._surface
        s.fill(_SKY)
        left, right = self._px(self.rail_limits[0], 0), self._px(self.rail_limits[1], 0)
        pygame.draw.line(s, _RAIL, left, right, 4)
        tx, _ = self._px(target, 0)
        pygame.draw.line(s, _TARGET, (tx, self.rail_y - 25), (tx, self.height - 10), 2)
        cx, cy = self._px(x, 0)
        pygame.draw.rect(s, _CART, pygame.Rect(cx - 30, cy - 14, 60, 28), border_radius=4)
        hp, pp = self._px(*hook), self._px(*payload)
        pygame.draw.aaline(s, _ROPE, (cx, cy), hp)
        pygame.draw.aaline(s, _ROPE, hp, pp)
        gfxdraw.aacircle(s, *hp, 7, _HOOK)
        gfxdraw.filled_circle(s, *hp, 7, _HOOK)
        pygame.draw.rect(s, _PAYLOAD, pygame.Rect(pp[0] - 14, pp[1] - 4, 28, 22), border_radius=3)
        self._text(f"t = {time:5.2f} s   x = {x:+.3f} m   target = {target:.2f} m", (10, 8))
        self._text(
            f"hook {math.degrees(th):+6.2f} deg   payload {math.degrees(tp):+6.2f} deg", (10, 28)
        )

        if self.render_mode == "human":
            self._window.blit(s, (0, 0))
            pygame.event.pump()
            pygame.display.flip()
            self._clock.tick(self.fps)
            return None
        return np.transpose(np.array(pygame.surfarray.pixels3d(s)), axes=(1, 0, 2)).copy()

    def _text(self, text: str, pos) -> None:
        if self._font is None:
            pygame.font.init()
            self._font = pygame.font.Font(None, 22)
        self._surface.blit(self._font.render(text, True, (20, 20, 20)), pos)

    def close(self) -> None:
        if self._window is not None:
            pygame.display.quit()
            self._window = None
        pygame.font.quit()
