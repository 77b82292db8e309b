#!/usr/bin/env bash
# The tables of results/plati2020/convergence.md: Omega over rings r in [r_min, R] of every
# finished convergence run, from its text dump (1 ms snapshots; run/ring_<r_min in mm>mm.h5 per
# point), then `shaker observables` with them, written to results/plati2020/observables.md
# (every run) and, pooled over the three beds of each setting by convergence_pool.py, to
# results/plati2020/convergence_pool.md.
# Usage: results/plati2020/convergence.sh [SHAKER]   (from the repository root, after
# `make convergence`)
set -euo pipefail
shaker=${1:-./target/release/shaker}
wf=workflows/plati2020_convergence.toml
ws=runs/plati2020-convergence
R=0.045
also=()
for rmin_mm in 00 02 05 10 20; do also+=("ring_${rmin_mm}mm.h5"); done
for dir in "$ws"/points/*/; do
  run="$dir/run"
  [ -f "$run/series.h5" ] && [ -f "$run/dump.native.txt" ] || continue
  dt=$(awk -F' = ' '/^timestep/ {print $2; exit}' "$dir/point.toml")
  for rmin_mm in 00 02 05 10 20; do
    out="$run/ring_${rmin_mm}mm.h5"
    [ -f "$out" ] && [ "$out" -nt "$run/dump.native.txt" ] && continue
    rmin=$(awk -v r="$rmin_mm" 'BEGIN {printf "%g", r / 1000}')
    "$shaker" series "$run/dump.native.txt" -o "$out" --ring "$rmin:$R" --dt "$dt" >/dev/null
  done
done
"$shaker" observables "$wf" --also "$(IFS=,; echo "${also[*]}")" > results/plati2020/observables.md.tmp
mv results/plati2020/observables.md.tmp results/plati2020/observables.md
"$shaker" observables "$wf" --also "$(IFS=,; echo "${also[*]}")" --json > "$ws/observables.json"
python3 results/plati2020/convergence_pool.py "$ws/observables.json" > results/plati2020/convergence_pool.md.tmp
mv results/plati2020/convergence_pool.md.tmp results/plati2020/convergence_pool.md
