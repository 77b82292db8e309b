#!/bin/sh
# Two tables of two-OU fits, each fitted as the study's fit stage does
# (`shaker fit --model two-ou --fmin 1e-3 --exclude 190:210`: debiased Hann Whittle):
#  - results/plati2020/run_length.md: the first T = 2.5, 5, 10, 20 and 40 s of Omega, Omega_I and
#    Omega_ring (2 mm <= r <= R) of each finished point of workflows/plati2020.toml
#    (STUDY/points/ID/run/series.h5, STUDY = the workspace of workflows/plati2020.toml,
#    runs/plati2020-e2e10 unless set);
#  - results/plati2020/rings.md: Omega over the grains beyond r_min = 0, 2, 5, 10 and 20 mm of
#    each convergence run (runs/plati2020-convergence/points/ID/run/ring_XXmm.h5, made by
#    results/plati2020/convergence.sh from the 1 ms text dumps; 5 s each), left as it is when
#    that workspace is absent.
# Needs python3-h5py and a built shaker. Run from the repository root:
#   sh results/plati2020/fit_tables.sh
set -eu
SHAKER=${SHAKER:-./target/release/shaker}
STUDY=${STUDY:-runs/plati2020-e2e10}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# fit_row LABEL FILE SERIES: one table row "| LABEL | var | kurtosis | tau1 | q1 | tau2 | q2 |"
# for /series/SERIES of FILE (var and kurtosis of the whole series).
fit_row() {
  stats=$(python3 -c '
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    y = f["series/" + sys.argv[2]][...]
y = y - y.mean()
v = float(np.mean(y * y))
print("%.3e %.1f" % (v, np.mean(y ** 4) / v ** 2))
' "$2" "$3")
  $SHAKER fit "$2" --model two-ou --series "$3" --fmin 1e-3 --exclude 190:210 --json 2>/dev/null |
    python3 -c '
import json, sys
r = json.load(sys.stdin)
label, var, kurt = sys.argv[1:4]
# a series far from Gaussian (shaker fit warns): its errors are lower bounds, its intervals too narrow
rough = any(w.startswith("the series is far from Gaussian") for w in r.get("warnings", []))
def cell(k):
    e = r.get("estimates", {}).get(k)
    v = r["params"][k]
    kind = (e or {}).get("status")
    if kind == "stderr":
        if rough:
            return "%.3g (s.e. >= %.2g)" % (v, e["stderr"])
        return "%.3g +- %.2g" % (v, e["stderr"])
    if kind == "interval":
        return "%.3g [%.2g, %.2g]%s" % (v, e["lo"], e["hi"], " (too narrow)" if rough else "")
    if kind == "undetermined":
        b = [("> %.2g" % e["lower"]) if e.get("lower") else "",
             ("< %.2g" % e["upper"]) if e.get("upper") else ""]
        b = ", ".join(x for x in b if x)
        return "undetermined" + (" (%s)" % b if b else "")
    return "%.3g (%s)" % (v, kind)
print("| %s | %s | %s | %s | %s | %s | %s |" % (label, var, kurt,
      cell("tau1"), cell("q1"), cell("tau2"), cell("q2")))
' "$1" $stats
}

# cut SRC SERIES T DST: the first T seconds of /series/SERIES of SRC as DST (status 3: too short)
cut() {
  python3 -c '
import sys, h5py
src, name, T, dst = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
with h5py.File(src, "r") as f:
    d = f["series/" + name]
    dt = float(d.attrs["dt"])
    n = int(round(T / dt))
    if n > d.shape[0]:
        sys.exit(3)
    x = d[:n]
with h5py.File(dst, "w") as g:
    g.create_group("series").create_dataset(name, data=x).attrs["dt"] = dt
' "$@"
}

header() {
  echo "Regenerate: \`sh results/plati2020/fit_tables.sh\` (after \`make reproduce\`); $($SHAKER --version)."
  echo "Two-OU fits with the fit stage's settings (debiased Hann Whittle, f >= 1e-3 Hz, 190-210 Hz"
  echo "excluded). \`+-\`: curvature error where trustworthy; \`[a, b]\`: 95 % profile interval;"
  echo "\`undetermined\`: the data do not decide it (with the one-sided 95 % bounds that exist)."
  echo "var and kurtosis: of the fitted series. Kurtosis above 10 (shaker fit warns: far from"
  echo "Gaussian): the errors are lower bounds, \`s.e. >= e\`, and the intervals too narrow."
  echo
}

out=results/plati2020/run_length.md
{
  echo "# Run length and the collective fits"
  echo
  header
  echo "The first T seconds after settling of each finished point of workflows/plati2020.toml:"
  echo "Omega, Omega_I and Omega_ring (the paper's Omega over the grains at 2 mm <= r <= R,"
  echo "\`[analysis] omega_ring\`; absent from points run without it)."
  echo
  echo "| point, series, T [s] | var [s^-2] | kurtosis | tau1 [s] | q1 [s^-2] | tau2 [s] | q2 [s^-2] |"
  echo "|---|---|---|---|---|---|---|"
  for dir in "$STUDY"/points/*/; do
    id=$(basename "$dir")
    [ -f "$dir/.stamps/run.json" ] && [ -f "$dir/run/series.h5" ] || continue
    for series in omega omega_i omega_ring; do
      for T in 2.5 5 10 20 40; do
        h5="$TMP/$id-$series-$T.h5"
        cut "$dir/run/series.h5" "$series" "$T" "$h5" || continue
        fit_row "$id, $series, $T" "$h5" "$series"
      done
    done
  done
} > "$TMP/run_length.md"
mv "$TMP/run_length.md" "$out.tmp" && mv "$out.tmp" "$out"
echo "written: $out"

out=results/plati2020/rings.md
# rings.md needs the convergence runs' ring files; without them (a workspace of the study
# alone) the committed table is left as it is
if ! ls runs/plati2020-convergence/points/*/run/ring_*mm.h5 >/dev/null 2>&1; then
  echo "kept: $out (no runs/plati2020-convergence/points/*/run/ring_*mm.h5)"
  exit 0
fi
{
  echo "# Omega beyond a minimum radius: the two-OU fits"
  echo
  header
  echo "Omega over the grains with r_min <= r <= R = 45 mm (\`shaker series --ring\`, from the 1 ms"
  echo "text dumps) of each 5 s convergence run at Gamma = 39.8, blade off (convergence.md);"
  echo "r_min = 0 is the paper's Omega sampled at 1 ms. Table I (Gamma = 39.8, coll. var. sim.):"
  echo "tau1 = 1.2e-2 s, q1 = 2.0e-3 s^-2, tau2 = 1.2e3 s, q2 = 6.1e-6 s^-2."
  echo
  echo "| run, r_min | var [s^-2] | kurtosis | tau1 [s] | q1 [s^-2] | tau2 [s] | q2 [s^-2] |"
  echo "|---|---|---|---|---|---|---|"
  for dir in runs/plati2020-convergence/points/*/; do
    id=$(basename "$dir" | sed 's/^gamma-39.8_//')
    for rmin in 00 02 05 10 20; do
      f="$dir/run/ring_${rmin}mm.h5"
      [ -f "$f" ] || continue
      cp "$f" "$TMP/ring.h5" # shaker fit adds its result to the file it reads
      fit_row "$id, ${rmin} mm" "$TMP/ring.h5" omega_ring
    done
  done
} > "$TMP/rings.md"
mv "$TMP/rings.md" "$out.tmp" && mv "$out.tmp" "$out"
echo "written: $out"
