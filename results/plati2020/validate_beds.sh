#!/bin/bash
# LAMMPS against the native engine from three settled beds instead of the insertion, 2.5 s
# shaken each (2.0 s of statistics): first with the native walls as stock LAMMPS's (`stock-*`),
# then the native defaults against the same LAMMPS record (`default-*`: a copy of it, LAMMPS
# reruns its last restart interval). Two sets:
#   e2e10  blade off at the study's setting (E = 2e10 Pa, dt = 1.25e-6 s; copies of
#          workflows/plati2020_validate_ring.toml) from the convergence study's beds
#          workflows/beds/plati2020_convergence_{a,b,c}.data; about 40 min on one core;
#   blade  blade on at the blade validation's setting (E = 2e9 Pa, dt = 2e-6 s; copies of
#          workflows/plati2020_validate_blade.toml) from three blade-on beds that `shaker bed`
#          settles from the point's insertion (its own seed, then seeds 2 and 3) 0.3 s on the
#          blade (free about the axis; the bed is turned back by the blade's angle, so that it
#          fits the blade at rest, where every run starts it) into runs/bladebeds/; about 1 h.
# Each bed's blake3 is written into the workflows, so a bed that is not this one is refused (the
# same code settles the same blade-on beds). Writes runs/<set>beds/*.toml and the validations
# in runs/plati2020-<set>bed-*/validate/ (e2e10: runs/kewall/, runs/plati2020-kewall-*), then
# copies their validate.md/json to results/plati2020/validate_<set>_beds/.
# Usage: results/plati2020/validate_beds.sh e2e10|blade [SHAKER]   (from the repository root)
set -euo pipefail
set_=${1:?usage: validate_beds.sh e2e10|blade [SHAKER]}
B=$(realpath "${2:-./target/release/shaker}")
root=$(pwd)
case $set_ in
  e2e10)
    base=workflows/plati2020_validate_ring.toml runs=runs/kewall ws=kewall
    declare -A bed=([a]=../../workflows/beds/plati2020_convergence_a.data
                    [b]=../../workflows/beds/plati2020_convergence_b.data
                    [c]=../../workflows/beds/plati2020_convergence_c.data)
    declare -A hash=(
      [a]=fcb4243321a91c95e43cfe9714120ccb418982ca982a22f863931fa181c087cb
      [b]=3b9ee9700f988632ffee883b417eb9a0caf90052c67881706b411b99aa356a53
      [c]=9c1172db34d57df369a3901923385e60b0d52c5ee85b371dead4b7e499d5d75d
    )
    edit=(-e "s|^young_modulus = 2e9|young_modulus = 2e10|" -e "s|^timestep = 2e-6|timestep = 1.25e-6|")
    ;;
  blade)
    base=workflows/plati2020_validate_blade.toml runs=runs/bladebeds ws=bladebed
    declare -A bed=([a]=bed_a.data [b]=bed_b.data [c]=bed_c.data)
    declare -A seed=([a]="" [b]="--seed 2" [c]="--seed 3")
    declare -A hash=(
      [a]=85ca19fa9c0055414479aa1a1633264bd3274807ea65fe07c9d6831625671592
      [b]=f856ea90952c8fdeca71292f2a25c06361bbf3d890389ee6a0df61c599aeca69
      [c]=0c87a63ffd6f6c653142e5b48b5a4cb94eca638f964e0b56b07b3480dc0d24ef
    )
    edit=()
    ;;
  *) echo "validate_beds.sh: unknown set $set_ (e2e10 or blade)" >&2; exit 2 ;;
esac
mkdir -p $runs
for b in a b c; do
  if [ $set_ = blade ] && [ ! -f $runs/${bed[$b]} ]; then
    "$B" bed $base ${seed[$b]} --output $runs/${bed[$b]}
  fi
  for w in stock default; do
    sed -e "s|^workspace = .*|workspace = \"../plati2020-$ws-$w-$b\"|" "${edit[@]}" \
        -e "s|^seed = 2020|seed = 2020\ninitial_bed = { path = \"${bed[$b]}\", blake3 = \"${hash[$b]}\" }|" \
        $base > $runs/$w-$b.toml
  done
done
cd $runs
for b in a b c; do
  # a FAIL exits non-zero; the record is written all the same
  "$B" report --validate stock-$b.toml --run-time 2.5 --warmup 0.5 --skip-liggghts --skip-audit \
    --native-wall-lever 0 --native-lammps-wall-curvature || true
  mkdir -p ../plati2020-$ws-default-$b/validate
  rm -rf ../plati2020-$ws-default-$b/validate/lammps
  cp -r ../plati2020-$ws-stock-$b/validate/lammps ../plati2020-$ws-default-$b/validate/
  cp ../plati2020-$ws-stock-$b/validate/initial_state.data ../plati2020-$ws-default-$b/validate/
  "$B" report --validate default-$b.toml --run-time 2.5 --warmup 0.5 --skip-liggghts --skip-audit \
    --resume || true
done
cd "$root"
for b in a b c; do
  for w in stock default; do
    d=results/plati2020/validate_${set_}_beds/$w-$b
    mkdir -p $d
    cp runs/plati2020-$ws-$w-$b/validate/validate.{md,json} $d/
  done
done
