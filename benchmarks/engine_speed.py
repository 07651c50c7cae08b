"""Engine speed: robot-steps/s (full-length and as it really runs), seconds per generation,
thread and batch scaling, and the peak memory of a run.

Run: ``python benchmarks/engine_speed.py`` (or as part of ``python -m benchmarks``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numba
import numpy as np

from roadevo.config import ExperimentConfig
from roadevo.controller import ctrnn
from roadevo.evolution.run import draw_environments, rng_for, trial_settings
from roadevo.optim.ga_operators import initial_population, next_generation
from roadevo.scene.road import straight_road
from roadevo.scene.scenes import colour_scene
from roadevo.scene.world_map import MapBuffer
from roadevo.trial.engine import Environment, TrialEngine, TrialSettings


def cruising_genomes(n: int, seed: int = 0) -> np.ndarray:
    """Genomes that drive straight at full speed (input weights slightly perturbed so that no two
    are equal). The cost of a step does not depend on the genome, only whether the trial goes on."""
    g = np.full((n, ctrnn.N_GENES), 0.5)
    g[:, ctrnn.BIAS_HIDDEN] = 1.0
    w_out = np.full((6, 7), 0.5)
    w_out[:, [1, 3]] = 1.0
    w_out[:, [0, 2]] = 0.0
    g[:, ctrnn.W_OUT] = w_out.ravel()
    g[:, ctrnn.W_IN] += np.random.default_rng(seed).normal(0, 1e-4, (n, 150))
    return g


FULL_LENGTH_TILES = 20
"""Straight roads of the evolution's 20 tiles (19.95 m): a cruising robot covers 10.8 m in
180 steps and never leaves them."""


def full_length_environments(n_roads: int = 2, scenes=(1, 2, 3)) -> list[Environment]:
    return [Environment(colour_scene(s), straight_road(FULL_LENGTH_TILES), 0.0, 1000 * r + s) for r in range(n_roads) for s in scenes]


def _best_rate(fn, repeats: int) -> tuple[float, float]:
    best = 0.0
    steps = 0
    for _ in range(repeats):
        t = time.perf_counter()
        steps = fn()
        best = max(best, steps / (time.perf_counter() - t))
    return best, steps


def engine_full_length(population: int = 60, threads: int | None = None, repeats: int = 3, preset: str = "standard",
                       reversal_neuron: bool = False) -> float:
    """Robot-steps/s with every trial forced to run all 180 steps (paper batch: 60 × 6).
    ``reversal_neuron``: networks with the reversal neuron, firing throughout (its weights at +10)."""
    envs = full_length_environments()
    engine = TrialEngine(envs, TrialSettings(sensor_preset=preset, reversal_neuron=reversal_neuron))
    genomes = cruising_genomes(population)
    if reversal_neuron:
        genomes = np.concatenate([genomes, np.ones((population, ctrnn.N_GENES_WITH_REVERSAL - ctrnn.N_GENES))], axis=1)
    engine.run(genomes[:1])
    before = numba.get_num_threads()
    try:
        if threads:
            numba.set_num_threads(threads)

        def once():
            res = engine.run(genomes)
            assert (res.steps == 180).all(), "a full-length trial ended early"
            return int(res.steps.sum())

        rate, _ = _best_rate(once, repeats)
    finally:
        numba.set_num_threads(before)
    return rate


def batch_scaling(batch_sizes=(6, 36, 360, 1200, 3600), repeats: int = 2) -> dict[int, float]:
    """Full-length robot-steps/s for batches of trials (genomes × 6 environments)."""
    envs = full_length_environments()
    engine = TrialEngine(envs)
    out = {}
    for n in batch_sizes:
        genomes = cruising_genomes(max(1, n // len(envs)))
        engine.run(genomes[:1])
        out[n] = _best_rate(lambda: int(engine.run(genomes).steps.sum()), repeats)[0]
    return out


def generation_seconds(generations: int = 8, cfg: ExperimentConfig = ExperimentConfig(), start: str = "random") -> dict:
    """Wall seconds of whole generations of the paper's config: drawing the environments,
    building their world maps, all trials, breeding.

    ``start='random'``: a fresh population as at a run's start (many trials end early).
    ``start='full'``: an upper bound for any phase of a run: the real generation's
    environments and maps are drawn and built (timed), but the trials are run by cruising
    genomes on straight 20-tile roads in the same scenes (timed), so that all 360 trials
    last the full 180 steps, which real trials never all do.
    """
    pop = initial_population(rng_for(cfg, 0, 0), cfg.ga, ctrnn.N_GENES) if start == "random" else cruising_genomes(cfg.ga.population)
    settings = trial_settings(cfg)
    map_buffer = MapBuffer()  # as roadevo.evolution.run.evolve does
    times, steps = [], []
    for g in range(generations + 1):
        t0 = time.perf_counter()
        envs = draw_environments(cfg, g)
        engine = TrialEngine(envs, settings, cfg.camera, map_buffer)
        t1 = time.perf_counter()
        if start == "full":
            engine = TrialEngine([Environment(e.scene, straight_road(FULL_LENGTH_TILES), 0.0, e.noise_seed) for e in envs], settings, cfg.camera)
        t2 = time.perf_counter()
        res = engine.run(pop)
        new_pop = next_generation(rng_for(cfg, 2, g), pop, res.individual_fitness(), cfg.ga)
        if start == "random":
            pop = new_pop
        elif not (res.steps == cfg.trial.max_steps).all():
            raise AssertionError("a full-length trial ended early")
        if g:  # generation 0 may include compilation
            times.append((t1 - t0) + (time.perf_counter() - t2))
            steps.append(int(res.steps.sum()))
    return {"median_s": float(np.median(times)), "min_s": float(np.min(times)), "mean_steps": float(np.mean(steps)),
            "each_s": [round(t, 4) for t in times]}


def map_build_seconds(generations: int = 10, reuse_buffer: bool = True, cfg: ExperimentConfig = ExperimentConfig()) -> float:
    """Median wall seconds of building one generation's world maps (the paper's config,
    generations 1..N), into one reused MapBuffer as evolve does, or into fresh memory."""
    from roadevo.camera.sensor import build_sensor_maps

    buffer = MapBuffer() if reuse_buffer else None
    times = []
    for g in range(generations + 1):
        envs = draw_environments(cfg, g)
        worlds = list({(id(e.scene), id(e.road)): (e.scene, e.road) for e in envs}.values())
        t0 = time.perf_counter()
        build_sensor_maps(worlds, cfg.camera, cfg.trial.sensor_preset, buffer)
        if g:
            times.append(time.perf_counter() - t0)
    return float(np.median(times))


def peak_rss_of_a_run(generations: int = 20) -> float:
    """Peak resident memory (MiB) of a separate process running a short paper-config evolution."""
    code = (
        "import resource, tempfile\n"
        "from roadevo.config import ExperimentConfig, replace\n"
        "from roadevo.evolution.run import evolve\n"
        f"evolve(replace(ExperimentConfig(), generations={generations}), tempfile.mkdtemp())\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return int(out.stdout.strip().splitlines()[-1]) / 1024.0


def measure_engine(quick: bool = False) -> dict:
    full_1 = engine_full_length(threads=1, repeats=2 if quick else 3)
    full_all = engine_full_length(threads=None, repeats=2 if quick else 3)
    reversing_1 = engine_full_length(threads=1, repeats=2 if quick else 3, reversal_neuron=True)
    gen_random = generation_seconds(4 if quick else 10, start="random")
    gen_full = generation_seconds(3 if quick else 10, start="full")
    res = {
        "threads": numba.config.NUMBA_NUM_THREADS,
        "engine_robot_steps_per_s": full_all,
        "engine_robot_steps_per_s_1_thread": full_1,
        "engine_thread_speedup": full_all / full_1,
        "engine_robot_steps_per_s_1_thread_reversal_neuron": reversing_1,
        "reversal_neuron_slowdown": full_1 / reversing_1,
        "generation_seconds_median": gen_full["median_s"],
        "generation_seconds_each": gen_full["each_s"],
        "generation_seconds_median_random_population": gen_random["median_s"],
        "generation_steps_random_population": gen_random["mean_steps"],
        "engine_robot_steps_per_s_as_run_random_population": gen_random["mean_steps"] / gen_random["median_s"],
        "projected_2000_generations_minutes": 2000 * gen_full["median_s"] / 60,
        "peak_rss_mib": peak_rss_of_a_run(5 if quick else 20),
    }
    if not quick:
        res["batch_scaling_robot_steps_per_s"] = {str(k): v for k, v in batch_scaling().items()}
    return res


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--maps", action="store_true", help="only time building a generation's maps, into a reused buffer and into fresh memory")
    args = ap.parse_args()
    if args.maps:
        print(json.dumps({"map_build_seconds_median": map_build_seconds(), "map_build_seconds_median_fresh_memory": map_build_seconds(reuse_buffer=False)}, indent=1))
    else:
        print(json.dumps(measure_engine(args.quick), indent=1))
