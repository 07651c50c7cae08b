#!/usr/bin/env bash
# Screening of the readings (docs/results.md, "Readings"): each reading of experiments/readings
# named on the command line, the paper's environments (3 scenes x 2 new roads a generation),
# GENERATIONS generations, seeds SEED..SEED+RUNS-1 -- the same seeds for every reading; two runs
# at a time, one Numba thread each (results do not depend on the thread count).
# Resumable: rerun the same command after an interruption; each run continues exactly.
#   experiments/screen_readings.sh runs/screen first roulette lab lab-linear
# Then: python experiments/summarise_screen.py runs/screen
set -euo pipefail
out=${1:?usage: screen_readings.sh OUT READING...}; shift
GENERATIONS=${GENERATIONS:-300}
SEED=${SEED:-101}
RUNS=${RUNS:-10}
JOBS=${JOBS:-2}
here=$(cd "$(dirname "$0")" && pwd)
for reading in "$@"; do
  [ -f "$here/readings/$reading.toml" ] || { echo "no reading $here/readings/$reading.toml" >&2; exit 2; }
done
one_run() {  # reading seed
  local dir="$out/$1/seed-$2"
  if [ -f "$dir/checkpoint.npz" ]; then
    NUMBA_NUM_THREADS=1 python -m roadevo evolve --out "$dir" --resume --generations "$GENERATIONS" >"$dir.log" 2>&1
  else
    mkdir -p "$out/$1"
    NUMBA_NUM_THREADS=1 python -m roadevo evolve --config "$here/readings/$1.toml" --seed "$2" \
      --generations "$GENERATIONS" --out "$dir" >"$dir.log" 2>&1
  fi
  echo "$(date +%T) $1 seed $2: $(tail -c 300 "$dir.log" | tr '\r' '\n' | grep -v '^$' | tail -1)"
}
export -f one_run; export out here GENERATIONS
for reading in "$@"; do
  for ((s = SEED; s < SEED + RUNS; s++)); do echo "$reading $s"; done
done | xargs -P "$JOBS" -L 1 bash -c 'one_run "$0" "$1"'
