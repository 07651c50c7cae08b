"""A hand-written steering rule through roadevo's own sensor (docs/results.md, "why").

Steer towards the side of the 5x5 grid whose green is brighter (rows 1-3, left two columns
against right two), at 0.7 of full speed, on 12 seeded evolution-style roads in colour
scene 3 (green: H on the road). It shows the grid carries what a road follower needs.

    python experiments/hand_steering.py [--scene-contrast 0.2]

(0.2, the colour scenes' contrast up to roadevo 0.1.0, is what docs/results.md measured.)
"""

import argparse

import numpy as np

from roadevo.envs.gymnasium_env import RoadFollowingEnv
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST


def main(argv=None, episodes: int = 12, steps: int = 400) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene-contrast", type=float, default=DEFAULT_SCENE_CONTRAST, metavar="C",
                    help=f"H - L of the colour scenes, in [0, 1] (default {DEFAULT_SCENE_CONTRAST}, evolution's)")
    args = ap.parse_args(argv)
    env = RoadFollowingEnv(max_steps=steps, scene_contrast=args.scene_contrast)
    stayed = 0
    for ep in range(episodes):
        obs, info = env.reset(seed=ep, options={"scene": 3, "heading_deg": 0.0})
        done, ret, terminated = False, 0.0, False
        while not done:
            green = obs[:, 1].reshape(5, 5)
            turn = np.clip((green[1:4, 0:2].mean() - green[1:4, 3:5].mean()) * 8, -0.6, 0.6)
            obs, reward, terminated, truncated, info = env.step([0.7 - turn, 0.7 + turn])
            ret += reward
            done = terminated or truncated
        stayed += not terminated
        print(f"road {ep}: {info['steps']} steps, tile {info['tile']}, {'left the road' if terminated else 'stayed on'}, return {ret:.0f}")
    print(f"stayed on {stayed} of {episodes} roads")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
