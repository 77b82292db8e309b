#!/usr/bin/env python3
"""LAMMPS's own time-step dependence at E = 2e10 Pa: results/plati2020/lammps_step.md.

Usage: python3 results/plati2020/lammps_step.py OBSERVABLES_JSON > results/plati2020/lammps_step.md

OBSERVABLES_JSON is `shaker observables workflows/plati2020_lammps_step.toml --json` (stock LAMMPS
at dt = 6.25e-7 and 1.25e-6 s, each from the three settled beds of the convergence study).
`make lammps-step` runs it all. Standard library only.

Per bed: each step's value and the relative change from 6.25e-7 to 1.25e-6 s. Over the beds:
the mean change and its standard error from the spread of the three paired changes (2 dof),
and, beside it, the mean of each step with the spread between beds as its error: the run-to-run
scatter that one run's batch-means errors do not see (convergence.md).
"""
import json
import math
import sys

FINE, COARSE = "0.000000625", "0.00000125"
OBSERVABLES = [("kinetic_energy", "KE [J]"), ("bed_height", "bed height [m]")]
SERIES = [("omega_i", "var(Omega_I) [s^-2]")]


def value(p, key):
    if key in p:
        return p[key]["value"]
    return p["series"][key]["variance"]["value"]


def mean_se(xs):
    m = sum(xs) / len(xs)
    var = sum((x - m) ** 2 for x in xs) / (len(xs) - 1)
    return m, math.sqrt(var / len(xs))


def main():
    with open(sys.argv[1]) as f:
        obs = json.load(f)
    runs = {}
    for p in obs["points"]:
        runs[(p["params"]["run.initial_bed"], p["params"]["run.timestep"])] = p
    beds = sorted({bed for bed, _ in runs})
    beds = [b for b in beds if (b, FINE) in runs and (b, COARSE) in runs]
    if len(beds) < 2:
        sys.exit("need both steps for at least two beds")
    span = {round(p["span"], 3) for p in obs["points"]}
    print("# LAMMPS's time step at E = 2e10 Pa")
    print()
    print(
        "Stock LAMMPS 20220106 (`workflows/plati2020_lammps_step.toml`), Gamma = 39.8, blade off, "
        "N = 2600, from each settled bed of the convergence study at dt = 6.25e-7 s (54 steps per "
        "contact) and 1.25e-6 s (27, the study's step); statistics over "
        f"{', '.join(str(s) for s in sorted(span))} s after {obs['warmup']} s of shaking "
        "(`shaker observables`). change = X(1.25e-6) / X(6.25e-7) - 1 on the same bed; its mean "
        f"over the {len(beds)} beds +- the standard error of that mean from their spread. "
        "Regenerate: `make lammps-step`."
    )
    print()
    print("| observable | bed | 6.25e-7 s | 1.25e-6 s | change |")
    print("|---|---|---|---|---|")
    for key, name in OBSERVABLES + SERIES:
        changes, fine, coarse = [], [], []
        for bed in beds:
            a, b = value(runs[(bed, FINE)], key), value(runs[(bed, COARSE)], key)
            changes.append(b / a - 1)
            fine.append(a)
            coarse.append(b)
            print(f"| {name} | {bed} | {a:.5g} | {b:.5g} | {100 * (b / a - 1):+.2f} % |")
        m, se = mean_se(changes)
        fm, fse = mean_se(fine)
        cm, cse = mean_se(coarse)
        print(
            f"| {name} | mean | {fm:.5g} +- {fse:.2g} | {cm:.5g} +- {cse:.2g} | "
            f"**{100 * m:+.2f} % +- {100 * se:.2f} %** ({m / se:+.1f} s.e.) |"
        )


if __name__ == "__main__":
    main()
