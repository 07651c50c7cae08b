"""Where a robot-step's time goes: the fast sensor alone against the whole engine step.

    python -m benchmarks.step_profile [--preset standard] [--repeats 3]

On one thread: (a) the sensor kernel ``sense_one`` called in a serial Numba loop for
64,800 consecutive poses along a straight road of the engine benchmark (the paper's
generation: 360 trials × 180 steps); (b) the engine running 60 cruising genomes on those
6 full-length environments (64,800 steps: sensor, noise channel, mixing, CTRNN,
kinematics, on-road test, fitness). Prints microseconds per frame and per step, best of
``--repeats``, and the sensor's share of a step.
"""

from __future__ import annotations

import argparse
import json

import numba
import numpy as np

from benchmarks.engine_speed import cruising_genomes, full_length_environments
from benchmarks.sensor_speed import _best_seconds
from roadevo._jit import njit_serial
from roadevo.camera.sensor import sense_one
from roadevo.trial.engine import TrialEngine, TrialSettings

FRAMES = 64_800


@njit_serial
def _sensor_loop(n, maps, tables):
    raw = np.empty((25, 3))
    checksum = 0.0
    for i in range(n):
        # a robot driving along the road, 6 cm a step, weaving a little
        sense_one(maps, tables, 0, (i % 180) * 0.06, 0.01 * (i % 7), 0.001 * (i % 13), raw)
        checksum += raw[12, 1]
    return checksum


def measure_step_profile(preset: str = "standard", repeats: int = 3) -> dict:
    engine = TrialEngine(full_length_environments(), TrialSettings(sensor_preset=preset))
    g = engine.sensor.geometry
    args = (engine.sensor.maps, engine.sensor.tables)
    genomes = cruising_genomes(FRAMES // (180 * engine.n_environments))
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        sensor_s = _best_seconds(lambda: _sensor_loop(FRAMES, *args), repeats)
        steps = int(engine.run(genomes).steps.sum())
        engine_s = _best_seconds(lambda: engine.run(genomes), repeats)
    finally:
        numba.set_num_threads(before)
    return {
        "preset": preset,
        "strata": g.n_strata,
        "sensor_us_per_frame": 1e6 * sensor_s / FRAMES,
        "engine_us_per_step": 1e6 * engine_s / steps,
        "sensor_share_of_step": (sensor_s / FRAMES) / (engine_s / steps),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="standard", help="fast-sensor preset (default standard)")
    ap.add_argument("--repeats", type=int, default=3, help="best of this many (default 3)")
    args = ap.parse_args(argv)
    print(json.dumps(measure_step_profile(args.preset, args.repeats), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
