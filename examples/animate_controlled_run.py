"""Save an animation of NSSTC-ISM moving the perturbed crane (paper case 2).

    python examples/animate_controlled_run.py            # docs/figures/nsstc_run.gif
    python examples/animate_controlled_run.py --controller ismc --out /tmp/ismc.gif

The controller runs at 1 kHz (one substep per env step); every ``--frame-every``
steps a frame is drawn with ``render_mode="rgb_array"`` and the frames are written
as a GIF. Needs the ``render`` extra (pygame, Pillow).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import crane_gym  # noqa: F401  (registers the envs)
from baselines import CONTROLLERS, ControllerPolicy
from crane_gym.envs import PAPER_NONZERO_STATE


def record(controller: str, seconds: float, frame_every: int, scale: float) -> list[np.ndarray]:
    from PIL import Image

    env = gym.make("DPCrane-v0", control_period=0.001, render_mode="rgb_array")
    policy = ControllerPolicy.from_env(env, controller)
    obs, _ = env.reset(seed=0, options={"initial_state": PAPER_NONZERO_STATE, "target": 1.0})
    frames = []
    steps = int(round(seconds / env.unwrapped.dt))
    for k in tqdm(range(steps), desc=f"{controller} run", unit="step"):
        if k % frame_every == 0:
            frame = Image.fromarray(env.render())
            size = (int(frame.width * scale), int(frame.height * scale))
            frames.append(frame.resize(size, Image.LANCZOS))
        action, _ = policy.predict(obs, episode_start=np.array([k == 0]))
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()
    return frames


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="nsstc", choices=sorted(CONTROLLERS))
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--frame-every", type=int, default=80, help="substeps per frame")
    parser.add_argument("--scale", type=float, default=0.6, help="frame size factor")
    parser.add_argument("--out", type=Path, default=Path("docs/figures/nsstc_run.gif"))
    args = parser.parse_args(argv)
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    frames = record(args.controller, args.seconds, args.frame_every, args.scale)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    ms = int(round(args.frame_every * 1000 * 0.001))  # real-time playback
    frames[0].save(
        args.out, save_all=True, append_images=frames[1:], duration=ms, loop=0, optimize=True
    )
    print(f"wrote {args.out} ({len(frames)} frames, {args.out.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
