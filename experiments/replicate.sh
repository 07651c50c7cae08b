#!/usr/bin/env bash
# The replication in docs/results.md, as it was run (2 cores; about 70 minutes in all).
# Every number in docs/results.md comes from the files these commands write.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/paper}
mkdir -p "$OUT"

# 1. Evolution: the paper's config under roadevo's first reading (the embedded default when
#    these runs were made; the default is now the lab reading, so the reading is named),
#    seeds 1 and 2, and the fixed-colour control on seed 1 (same environments generation by
#    generation as seed 1), one Numba thread each so that three runs share two cores.
FIRST=experiments/readings/first.toml
for s in 1 2; do
  NUMBA_NUM_THREADS=1 roadevo evolve --config "$FIRST" --seed "$s" --out "$OUT/seed-$s" --quiet &
done
NUMBA_NUM_THREADS=1 roadevo evolve --config "$FIRST" --config experiments/fixed-colour.toml --seed 1 \
  --out "$OUT/fixed-seed-1" --quiet &
wait
#    Four more seeds of the paper's config, two at a time (roadevo's own multi-run mode).
roadevo evolve --config "$FIRST" --runs 4 --seed 3 --out "$OUT" --quiet
roadevo evolve --config "$FIRST" --runs 4 --seed 7 --out "$OUT" --quiet

# 2. Post-evaluation (docs/postevaluation.md), into results/ (committed as docs/results/).
roadevo test1 "$OUT"/seed-{1,2,3,4,5,6,7,8,9,10} --top 100 --out results/test1 --quiet
roadevo test1 "$OUT/fixed-seed-1" --top 100 --out results/test1-fixed --quiet
# Test II runs the precise sensor by default (the one that meets the fidelity contract with its textures)
roadevo test2 "$OUT/seed-6" "$OUT/seed-1" --out results/test2 --quiet
for p in fast standard precise; do
  roadevo test1 "$OUT/seed-6" --top 10 --sensor-preset "$p" --out "results/presets/$p" --quiet
done
roadevo report "$OUT"/seed-{1,2,3,4,5,6,7,8,9,10} "$OUT/fixed-seed-1" --test1 results/test1 --test2 results/test2 --out results/report.md --quiet
roadevo plot "$OUT/seed-6" "$OUT/seed-1" "$OUT/seed-2" "$OUT/fixed-seed-1" --out results/plots
