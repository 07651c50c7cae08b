"""Wall time of the post-evaluation of one agent: Test I (225 trials) and Test II (2250 trials).

Run as ``python benchmarks/postevaluation_speed.py [--genome FILE]``: prints one JSON object.
:func:`measure_postevaluation` returns the same dictionary.

The default agent is a random genome (``numpy.random.default_rng(0)``, uniform genes). Such a
genome seldom leaves the road quickly: most of its trials turn on the spot until the
1000-step limit, so its times are close to the worst case; an agent that drives off at once
(the straight driver of the tests) would flatter the numbers. The times are what a user of
``roadevo test1`` / ``roadevo test2`` with one agent waits once the compiled kernels are
loaded (a warm-up trial of each test loads them first): world maps, sky tables, textures
and trials. Each test's maps are built once for all agents evaluated together, so a second
agent in the same call costs only its trials.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numba
import numpy as np

from roadevo.config import ExperimentConfig
from roadevo.evaluation.agents import load_genome_file
from roadevo.evaluation.postevaluation import TEST2_SENSOR_PRESET, evaluate_genomes, postevaluation_settings, test1_suite, test2_suite


def measure_postevaluation(genome: np.ndarray | None = None) -> dict:
    """Seconds of Test I and Test II of one agent (default: the random genome above)."""
    described = "given" if genome is not None else "random: numpy default_rng(0).random(243)"
    genome = np.random.default_rng(0).random(243) if genome is None else np.asarray(genome, dtype=np.float64)
    cfg = ExperimentConfig()
    # each test with its default sensor: the run's own (standard) for Test I, precise for Test II
    suites = {"test1": (test1_suite(), postevaluation_settings(cfg)),
              "test2": (test2_suite(), postevaluation_settings(cfg, TEST2_SENSOR_PRESET))}
    for trials, settings in suites.values():
        evaluate_genomes(genome, trials[:1], settings)  # loads the compiled kernels
    out = {"genome": described, "numba_threads": numba.get_num_threads()}
    for name, (trials, settings) in suites.items():
        out[f"{name}_sensor_preset"] = settings.sensor_preset
        t0, c0 = time.perf_counter(), time.process_time()
        result = evaluate_genomes(genome, trials, settings)
        out[f"{name}_seconds_one_agent"] = round(time.perf_counter() - t0, 2)
        # CPU seconds of all threads: on a shared machine, steadier than the wall time
        out[f"{name}_cpu_seconds_one_agent"] = round(time.process_time() - c0, 2)
        out[f"{name}_trials"] = len(trials)
        out[f"{name}_steps"] = int(result.steps.sum())
        out[f"{name}_success_pct"] = round(100.0 * float(result.success.mean()), 2)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--genome", help="genome file (.npy or .json) to time instead of the random genome")
    args = p.parse_args(argv)
    print(json.dumps(measure_postevaluation(load_genome_file(args.genome) if args.genome else None), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
