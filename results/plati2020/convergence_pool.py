#!/usr/bin/env python3
"""The pooled table of results/plati2020/convergence.md: every setting (time step, Young's
modulus) of workflows/plati2020_convergence.toml ran from three settled beds; this averages each
converging observable over the beds and takes its error from the spread between them (the
run-to-run scatter, which one run's batch-means error does not see), then gives each setting's
distance from the stiffest and finest run in combined standard errors.

Input: the JSON of `shaker observables workflows/plati2020_convergence.toml --also
ring_00mm.h5,...,ring_20mm.h5 --json` (results/plati2020/convergence.sh writes it as
runs/plati2020-convergence/observables.json). Standard library only.

Errors: the between-bed variance of an observable is pooled over the settings (each setting's
three runs give two degrees of freedom; six settings give twelve), assuming one scatter for all
settings (each setting's own spread is printed beside it to show whether that holds). A setting's
mean then has the error s / sqrt(K), and the distance of two settings is
|m_a - m_b| / (s sqrt(1/K_a + 1/K_b)). The mean of the runs' own batch-means errors, divided by
sqrt(K), is printed too: where it is smaller than the scatter's, the single-run errors are too
small to judge convergence with.
"""

import json
import math
import sys

REFERENCE = (f"{6.25e-7:g}", f"{2e10:g}")  # (dt, E) of the stiffest and finest run
OBSERVABLES = [
    ("KE [mJ]", lambda p: p["kinetic_energy"], 1e3),
    ("bed height [mm]", lambda p: p["bed_height"], 1e3),
    ("var(Omega_I) [1e-4 s^-2]", lambda p: p["series"]["omega_i"]["variance"], 1e4),
    ("var(Omega), r >= 2 mm [1e-3 s^-2]", lambda p: p["series"]["omega_ring (ring_02mm)"]["variance"], 1e3),
    ("var(Omega), r >= 5 mm [1e-3 s^-2]", lambda p: p["series"]["omega_ring (ring_05mm)"]["variance"], 1e3),
    ("var(Omega), r >= 10 mm [1e-3 s^-2]", lambda p: p["series"]["omega_ring (ring_10mm)"]["variance"], 1e3),
]


def setting(p):
    dt = float(p["timestep"])
    e = float(p["params"]["system.grains.young_modulus"])
    return (f"{dt:g}", f"{e:g}")


def main():
    data = json.load(open(sys.argv[1]) if len(sys.argv) > 1 else sys.stdin)
    groups = {}
    for p in data["points"]:
        groups.setdefault(setting(p), []).append(p)
    if REFERENCE not in groups:
        sys.exit(f"no reference run (dt, E) = {REFERENCE} among {sorted(groups)}")
    order = [REFERENCE] + sorted((k for k in groups if k != REFERENCE), key=lambda k: (float(k[1]), float(k[0])))
    beds = {len(v) for v in groups.values()}
    print(f"Each setting: {', '.join(str(len(groups[k])) for k in order)} runs (one per bed); "
          f"after {data['warmup']} s of shaking.\n")
    pooled, dofs = {}, 0
    for name, get, scale in OBSERVABLES:
        ss, dof = 0.0, 0
        for k in order:
            v = [get(p)["value"] * scale for p in groups[k]]
            if len(v) > 1:
                m = sum(v) / len(v)
                ss += sum((x - m) ** 2 for x in v)
                dof += len(v) - 1
        pooled[name] = math.sqrt(ss / dof) if dof else float("nan")
        dofs = dof
    head = "| E [Pa], dt [s] | " + " | ".join(name for name, _, _ in OBSERVABLES) + " |"
    print(head)
    print("|---" * (len(OBSERVABLES) + 1) + "|")
    means = {}
    for k in order:
        cells = []
        for name, get, scale in OBSERVABLES:
            v = [get(p)["value"] * scale for p in groups[k]]
            m = sum(v) / len(v)
            means[(k, name)] = (m, len(v))
            se = pooled[name] / math.sqrt(len(v))
            cell = f"{m:.4g} +- {se:.2g}"
            if k != REFERENCE:
                mr, kr = means[(REFERENCE, name)]
                d = abs(m - mr) / (pooled[name] * math.sqrt(1 / len(v) + 1 / kr))
                cell += f" ({'**' if d >= 2 else ''}{d:.1f}{'**' if d >= 2 else ''})"
            cells.append(cell)
        label = f"{k[1]}, {k[0]}" + (" (reference)" if k == REFERENCE else "")
        print(f"| {label} | " + " | ".join(cells) + " |")
    print("\nIn brackets: the distance from the reference in combined standard errors (bold from 2).")
    print(f"\nThe spread between beds (s, pooled over the settings: {dofs} degrees of freedom), each"
          " setting's own spread, and the runs' mean batch-means error:\n")
    print("| observable | pooled s | own spread per setting (" + ", ".join(f"{k[1]}/{k[0]}" for k in order)
          + ") | mean batch-means error of one run |")
    print("|---|---|---|---|")
    for name, get, scale in OBSERVABLES:
        own = []
        for k in order:
            v = [get(p)["value"] * scale for p in groups[k]]
            m = sum(v) / len(v)
            own.append(math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan"))
        errs = [get(p)["stderr"] * scale for k in order for p in groups[k]]
        lower = sum(1 for k in order for p in groups[k] if not get(p)["converged"])
        print(f"| {name} | {pooled[name]:.3g} | " + ", ".join(f"{x:.3g}" for x in own)
              + f" | {sum(errs) / len(errs):.3g} ({lower} of {len(errs)} lower bounds) |")
    cost = {k: [p["sim_s_per_hour"] for p in groups[k] if p.get("sim_s_per_hour")] for k in order}
    print("\nCost (simulated s per wall hour, mean over the beds; two runs at once on this 2-core machine): "
          + ", ".join(f"{k[1]}/{k[0]}: {sum(c) / len(c):.0f}" for k, c in cost.items() if c) + ".")
    if len(beds) != 1:
        print(f"\nNote: the settings have unequal numbers of runs ({sorted(beds)}).")


if __name__ == "__main__":
    main()
