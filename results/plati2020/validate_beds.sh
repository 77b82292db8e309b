#!/bin/bash
# LAMMPS against the native engine at the study's setting (E = 2e10 Pa, dt = 1.25e-6 s) from
# the three settled beds of the convergence study, 2.5 s shaken (2.0 s of statistics), blade
# off: first with the native walls as stock LAMMPS's (`stock-*`), then the native defaults
# against the same LAMMPS record (`default-*`: a copy of it, LAMMPS reruns its last restart
# interval). Writes runs/kewall/*.toml (copies of workflows/plati2020_validate_ring.toml) and
# the validations in runs/plati2020-kewall-*/validate/, then copies their validate.md/json to
# results/plati2020/validate_e2e10_beds/. About 40 min on one core.
# Usage: results/plati2020/validate_beds.sh [SHAKER]   (run from the repository root)
set -euo pipefail
B=${1:-./target/release/shaker}
B=$(realpath "$B")
root=$(pwd)
mkdir -p runs/kewall
declare -A hash=(
  [a]=fcb4243321a91c95e43cfe9714120ccb418982ca982a22f863931fa181c087cb
  [b]=3b9ee9700f988632ffee883b417eb9a0caf90052c67881706b411b99aa356a53
  [c]=9c1172db34d57df369a3901923385e60b0d52c5ee85b371dead4b7e499d5d75d
)
for b in a b c; do
  for w in stock default; do
    sed -e "s|^workspace = .*|workspace = \"../plati2020-kewall-$w-$b\"|" \
        -e "s|^young_modulus = 2e9|young_modulus = 2e10|" \
        -e "s|^timestep = 2e-6|timestep = 1.25e-6|" \
        -e "s|^seed = 2020|seed = 2020\ninitial_bed = { path = \"../../workflows/beds/plati2020_convergence_$b.data\", blake3 = \"${hash[$b]}\" }|" \
        workflows/plati2020_validate_ring.toml > runs/kewall/$w-$b.toml
  done
done
cd runs/kewall
for b in a b c; do
  # a FAIL exits non-zero; the record is written all the same
  "$B" report --validate stock-$b.toml --run-time 2.5 --warmup 0.5 --skip-liggghts --skip-audit \
    --native-wall-lever 0 --native-lammps-wall-curvature || true
  mkdir -p ../plati2020-kewall-default-$b/validate
  rm -rf ../plati2020-kewall-default-$b/validate/lammps
  cp -r ../plati2020-kewall-stock-$b/validate/lammps ../plati2020-kewall-default-$b/validate/
  cp ../plati2020-kewall-stock-$b/validate/initial_state.data ../plati2020-kewall-default-$b/validate/
  "$B" report --validate default-$b.toml --run-time 2.5 --warmup 0.5 --skip-liggghts --skip-audit \
    --resume || true
done
cd "$root"
for b in a b c; do
  for w in stock default; do
    d=results/plati2020/validate_e2e10_beds/$w-$b
    mkdir -p $d
    cp runs/plati2020-kewall-$w-$b/validate/validate.{md,json} $d/
  done
done
