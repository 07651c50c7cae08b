"""Keep a finished run small for the repository: write its best_genomes.kept.npz, the best genomes
of the generations Test I takes (and any agent its test1/ or test2/ results name), so that the
run's committed files are config.toml, generations.csv, provenance.json (where the run has one),
that file and its test results.

    python experiments/keep_test1_genomes.py docs/results/worst-scene-2000/*/seed-* [--top 100]

A 2000-generation run's best_genomes.npy costs about 0.6 MB in git, the kept file about 0.09 MB;
every other generation's best genome is one `roadevo evolve --config RUN/config.toml` away (a run
is a pure function of its config, tested to the bit). Readers (Test I, Test II, replay, the
perception analysis) take the kept file where best_genomes.npy is absent. The full file stays.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from roadevo.analysis.postevaluation_files import POSTEVALUATION_JSON
from roadevo.evaluation.postevaluation import test1_generations
from roadevo.evolution.rundir import keep_best_genomes, require_run_dir

DEFAULT_TOP = 100
"""Test I's generations per run when the run's test1/ does not say (the paper's top 100)."""


def kept_generations(run_dir: Path, top: int | None = None) -> list[int]:
    """The generations to keep: Test I's top ones (``top``, else test1/'s own, else 100) and
    every agent the run's test1/ and test2/ results name."""
    meta = {test: json.loads(path.read_text()) for test in ("test1", "test2")
            if (path := run_dir / test / POSTEVALUATION_JSON).is_file()}
    chosen = {int(a["generation"]) for m in meta.values() for a in m.get("agents", []) if a.get("generation") is not None}
    top = top or meta.get("test1", {}).get("top") or DEFAULT_TOP
    chosen.update(test1_generations(run_dir, top))
    return sorted(chosen)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR", help="finished run directories")
    ap.add_argument("--top", type=int, default=None, help="Test I's generations per run (default: what the run's test1/ says, else 100)")
    args = ap.parse_args(argv)
    for run in args.runs:
        require_run_dir(run)
        generations = kept_generations(run, args.top)
        path = keep_best_genomes(run, generations)
        print(f"{path}: {len(generations)} generations, {path.stat().st_size / 1e3:.0f} kB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
