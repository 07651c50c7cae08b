"""Steps per second of the Gymnasium environments, against Gymnasium's CarRacing-v3 in the same run.

    python -m benchmarks.vector_env_speed [--quick]

- the native vector environment (``gymnasium.make_vec("roadevo/RoadFollowing-v0",
  num_envs=N)``) for N = 1, 64, 1024, 4096: robot-steps/s = N × vector steps / seconds;
- the single environment (``gymnasium.make("roadevo/RoadFollowing-v0")``, wrappers and all),
  stepped from Python;
- ``gymnasium.make("CarRacing-v3")`` (Box2D physics and its 96 × 96 pixel observation, the
  pixel-based driving task Gymnasium ships), stepped the same way;
- the vector environment at N = 1024 with ``perception="dynamic"`` (the colour weights as
  actions), without and with ``reversal=True`` (the reversal neuron's output as a sixth
  action), back to back: ``reversal_vs_dynamic_1024`` is what the reversal branch costs.

Every environment runs with its default settings, a seeded noisy forward policy (actions
drawn beforehand, not timed) and its own episode ends and resets (the vector environment's
autoresets included), best of ``repeats`` after a warm-up (Numba compilation is not timed).
CarRacing needs ``pip install "gymnasium[box2d]"``; without it its numbers are None and
``carracing_error`` says why. The issue's goal: the vector environment at N = 1024 at least
1000 × CarRacing's steps/s on the 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from benchmarks.sensor_speed import _best_seconds

VECTOR_SIZES = (1, 64, 1024, 4096)
ROBOT_STEPS = 200_000
"""Robot-steps per timed run of the vector environment (at least 20 vector steps, at most 2000)."""
ACTION_BANK = 16
"""Distinct pre-drawn action arrays, cycled."""


def _forward_actions(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Noisy forward driving in [-1, 1]: about 0.6 per wheel, ±0.3."""
    return np.clip(rng.normal(0.6, 0.3, shape), -1.0, 1.0).astype(np.float32)


def _dynamic_actions(rng: np.random.Generator, shape: tuple[int, ...], reversal: bool) -> np.ndarray:
    """Noisy forward driving, colour weights U(0, 1) and, with ``reversal``, a reversal output
    U(0, 1) (above the threshold in about half the steps, so that both branches run)."""
    wheels = _forward_actions(rng, (*shape, 2))
    rest = rng.uniform(0.0, 1.0, (*shape, 4 if reversal else 3)).astype(np.float32)
    return np.concatenate([wheels, rest], axis=-1)


def vector_env_rate(n: int, repeats: int, robot_steps: int = ROBOT_STEPS, **env_kwargs) -> float:
    """Robot-steps/s of the native vector environment with ``n`` robots (``env_kwargs`` go to
    ``gymnasium.make_vec``; with ``perception="dynamic"`` the actions carry colour weights)."""
    import gymnasium as gym

    import roadevo  # noqa: F401  (registers the environment)

    envs = gym.make_vec("roadevo/RoadFollowing-v0", num_envs=n, **env_kwargs)
    envs.reset(seed=0)
    rng = np.random.default_rng(1)
    if env_kwargs.get("perception") == "dynamic":
        bank = _dynamic_actions(rng, (ACTION_BANK, n), bool(env_kwargs.get("reversal")))
    else:
        bank = _forward_actions(rng, (ACTION_BANK, n, 2))
    steps = int(np.clip(robot_steps // n, 20, 2000))

    def run():
        for t in range(steps):
            envs.step(bank[t % ACTION_BANK])

    seconds = _best_seconds(run, repeats)
    envs.close()
    return n * steps / seconds


def single_env_rate(env_id: str, steps: int, repeats: int, action_of) -> float:
    """Steps/s of one Gymnasium environment made by id, resetting when an episode ends."""
    import gymnasium as gym

    env = gym.make(env_id)
    env.reset(seed=0)
    bank = [action_of(np.random.default_rng(k)) for k in range(ACTION_BANK)]

    def run():
        for t in range(steps):
            _, _, terminated, truncated, _ = env.step(bank[t % ACTION_BANK])
            if terminated or truncated:
                env.reset()

    seconds = _best_seconds(run, repeats)
    env.close()
    return steps / seconds


def measure_vector_env(quick: bool = False) -> dict:
    """The suite's entries: ``vector_env_steps_per_s_<N>``, ``single_env_steps_per_s``,
    ``carracing_steps_per_s`` and the ratios to it (``vector_env_vs_carracing_<N>``) and to the
    single environment (``vector_env_vs_single_env_<N>``); ``dynamic_steps_per_s_1024``,
    ``reversal_steps_per_s_1024`` and their ratio ``reversal_vs_dynamic_1024``."""
    import roadevo  # noqa: F401

    repeats = 2 if quick else 3
    out: dict = {}
    out["single_env_steps_per_s"] = single_env_rate("roadevo/RoadFollowing-v0", 300 if quick else 1000, repeats,
                                                    lambda rng: _forward_actions(rng, (2,)))
    try:
        import Box2D  # noqa: F401  (CarRacing's physics: gymnasium[box2d])

        # CarRacing's action: steering in [-1, 1], gas and brake in [0, 1]
        car = single_env_rate("CarRacing-v3", 200 if quick else 500, repeats,
                              lambda rng: np.array([rng.uniform(-0.3, 0.3), 0.5, 0.0], np.float32))
        out["carracing_steps_per_s"] = car
        out["carracing_error"] = None
    except Exception as e:  # the baseline is optional: report why it is missing
        car = None
        out["carracing_steps_per_s"] = None
        out["carracing_error"] = f"CarRacing-v3 could not run ({type(e).__name__}: {e}); install it with pip install \"gymnasium[box2d]\""
    for n in VECTOR_SIZES:
        rate = vector_env_rate(n, repeats, ROBOT_STEPS // 4 if quick else ROBOT_STEPS)
        out[f"vector_env_steps_per_s_{n}"] = rate
        out[f"vector_env_vs_single_env_{n}"] = rate / out["single_env_steps_per_s"]
        out[f"vector_env_vs_carracing_{n}"] = rate / car if car else None
    robot_steps = ROBOT_STEPS // 4 if quick else ROBOT_STEPS
    dynamic = vector_env_rate(1024, repeats, robot_steps, perception="dynamic")
    reversal = vector_env_rate(1024, repeats, robot_steps, perception="dynamic", reversal=True)
    out["dynamic_steps_per_s_1024"] = dynamic
    out["reversal_steps_per_s_1024"] = reversal
    out["reversal_vs_dynamic_1024"] = reversal / dynamic
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.vector_env_speed", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats (a smoke run, not for reporting)")
    args = ap.parse_args(argv)
    t0 = time.time()
    res = measure_vector_env(args.quick)
    res["seconds"] = time.time() - t0
    print(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
