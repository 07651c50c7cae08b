"""Where agents come from: a run directory (best of a generation) or a genome file."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from roadevo.config import ExperimentConfig, load_config
from roadevo.controller.ctrnn import GENOME_LENGTHS, GENOME_LENGTHS_TEXT, N_GENES, N_GENES_WITH_REVERSAL
from roadevo.errors import GenomeError, RunDirError
from roadevo.evolution.rundir import (BEST_GENOMES_FILE, CONFIG_FILE, RUN_DIR_PREFIX, best_genome_of, load_best_genomes,
                                      read_generations)


@dataclass(frozen=True)
class Agent:
    genome: np.ndarray
    label: str
    """How tables name it: 'RUN-GEN' for run agents, the file stem otherwise."""
    run_dir: Path | None = None
    generation: int | None = None


def validate_genome(values, source: str) -> np.ndarray:
    g = np.asarray(values, dtype=np.float64).reshape(-1) if np.size(values) in GENOME_LENGTHS else None
    if g is None:
        raise GenomeError(f"{source}: a genome holds {GENOME_LENGTHS_TEXT}, got {np.size(values)} numbers")
    if not np.all(np.isfinite(g)):
        raise GenomeError(f"{source}: genome has non-finite values (gene {int(np.flatnonzero(~np.isfinite(g))[0])})")
    if g.min() < 0 or g.max() > 1:
        i = int(np.flatnonzero((g < 0) | (g > 1))[0])
        raise GenomeError(f"{source}: genes must lie in [0, 1]; gene {i} = {g[i]!r}")
    return g


def load_genome_file(path: str | Path) -> np.ndarray:
    """A genome from ``.npy`` (243 numbers, or 249 with the reversal neuron) or ``.json`` (a list of them)."""
    p = Path(path)
    if not p.exists():
        raise GenomeError(f"{p}: genome file not found")
    if p.suffix.lower() == ".npy":
        try:
            data = np.load(p, allow_pickle=False)
        except (OSError, ValueError) as e:
            raise GenomeError(f"{p}: not a readable .npy array ({e})") from None
    elif p.suffix.lower() == ".json":
        try:
            data = json.loads(p.read_text())
        except json.JSONDecodeError as e:
            raise GenomeError(f"{p}: not valid JSON ({e.msg} at line {e.lineno})") from None
        if isinstance(data, dict) and "genome" in data:
            data = data["genome"]
        if not isinstance(data, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in data):
            raise GenomeError(f"{p}: expected a JSON list of {N_GENES} numbers (or {{\"genome\": [...]}})")
    else:
        raise GenomeError(f"{p}: unknown genome file type {p.suffix!r}: expected .npy or .json")
    return validate_genome(data, str(p))


def run_label(run_dir: Path) -> str:
    """Short run name for tables: the directory name, without a 'seed-' prefix."""
    name = run_dir.name
    return name.removeprefix(RUN_DIR_PREFIX)


def load_agent(spec: str | Path, generation: int | None = None) -> Agent:
    """A run directory (best of ``generation``, default the fittest generation) or a genome file."""
    p = Path(spec)
    if p.is_dir():
        genomes = load_best_genomes(p)
        if generation is None:
            rows = read_generations(p)
            best = np.array([r["best_fitness"] for r in rows])
            generation = int(np.nanargmax(best)) if best.size else 0
        if not 0 <= generation < genomes.shape[0]:
            raise RunDirError(f"{p}: generation {generation} not in the run (0..{genomes.shape[0] - 1})")
        return Agent(validate_genome(best_genome_of(genomes, generation, p), f"{p / BEST_GENOMES_FILE}[{generation}]"),
                     f"{run_label(p)}-{generation}", p, generation)
    if generation is not None:
        raise GenomeError(f"{p}: --generation needs a run directory, not a genome file")
    return Agent(load_genome_file(p), p.stem)


def run_config(agent: Agent):
    """The config of the run an agent came from; for a genome file the defaults, with the
    reversal neuron when the genome has its genes (its length is the only thing it says)."""
    if agent.run_dir is not None and (agent.run_dir / CONFIG_FILE).exists():
        return load_config(agent.run_dir / CONFIG_FILE)
    cfg = ExperimentConfig()
    if agent.genome.size == N_GENES_WITH_REVERSAL:
        cfg = replace(cfg, trial=replace(cfg.trial, reversal_neuron=True))
    return cfg
