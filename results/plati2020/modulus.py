#!/usr/bin/env python3
"""The study at two moduli, point by point: results/plati2020/modulus.md.

Usage: python3 results/plati2020/modulus.py A_WORKSPACE B_WORKSPACE > results/plati2020/modulus.md

Each workspace holds `observables.json` (`shaker observables WORKFLOW --json`) and
`report/summary.json` (`shaker make WORKFLOW`); A is workflows/plati2020_e2e9.toml's (E = 2e9 Pa,
dt = 2e-6 s), B workflows/plati2020.toml's (E = 2e10 Pa, dt = 1.25e-6 s). `make modulus` runs
both studies and this. Standard library only.

For every point and observable: A's value, B's, the ratio B/A and the distance
(B - A) / sqrt(se_A^2 + se_B^2). An error that is a lower bound (`s.e. >= e`: the batch-means
error still grew over 4x longer blocks, or a series of kurtosis > 10, whose Whittle errors
assume a Gaussian process) makes the distance an upper bound, printed `<= k`; a value without
an error (undetermined, at a search bound) has no distance.
"""
import json
import math
import sys

KURTOSIS_GAUSSIAN = 10.0


def load(ws):
    with open(f"{ws}/observables.json") as f:
        obs = {p["point"]: p for p in json.load(f)["points"]}
    with open(f"{ws}/report/summary.json") as f:
        summary = json.load(f)
    fits = {p["fits"]["point"]: p["fits"]["fits"] for p in summary["points"]}
    return obs, fits, summary


def level(p, key):
    """(value, stderr, lower_bound, reason for no stderr) of a batch-means level, or None."""
    e = p.get(key)
    if not e:
        return None
    return e["value"], e["stderr"], not e["converged"], None


def variance(p, series):
    s = p["series"].get(series)
    if not s:
        return None
    v = s["variance"]
    return v["value"], v["stderr"], (not v["converged"]) or s["kurtosis"] > KURTOSIS_GAUSSIAN, None


def two_ou(p, series, param):
    s = p["series"].get(series)
    if not s or param not in s.get("two_ou", {}):
        return None
    value, se = s["two_ou"][param]
    # the observables' table gives no reason for a missing error
    return value, se, s["kurtosis"] > KURTOSIS_GAUSSIAN, "no error: undetermined or at a bound"


def tracer(fits, point, param, kurt):
    for f in fits.get(point, []):
        if f["series"] == "blade" and f["model"] == "tracer3" and param in f["params"]:
            est = f["estimates"].get(param, {})
            se = est.get("stderr") if est.get("status") == "stderr" else None
            return f["params"][param], se, kurt > KURTOSIS_GAUSSIAN, why(est)
    return None


def why(est):
    """What a fit estimate without a standard error is: its interval or bound."""
    status = est.get("status")
    if status == "interval":
        return f"95 %: {est['lo']:.3g}..{est['hi']:.3g}"
    if status == "undetermined":
        lo, hi = est.get("lower"), est.get("upper")
        if lo is not None:
            return f"undetermined, > {lo:.3g}"
        if hi is not None:
            return f"undetermined, < {hi:.3g}"
        return "undetermined, no bound"
    return "no error"


def fmt(x):
    value, se, bound, reason = x
    if se is None:
        return f"{value:.4g} ({reason or 'no error'})"
    return f"{value:.4g} " + (f"(s.e. >= {se:.2g})" if bound else f"+- {se:.2g}")


def compare(a, b):
    if a is None or b is None:
        return "-", "-"
    ratio = f"{b[0] / a[0]:.3f}" if a[0] != 0 else "-"
    if a[1] is None or b[1] is None:
        return ratio, "-"
    d = (b[0] - a[0]) / math.hypot(a[1], b[1])
    return ratio, (f"<= {d:+.1f}" if (a[2] or b[2]) else f"{d:+.1f}")


def provenance(summary):
    p = summary["points"][0]["provenance"]
    return f"shaker {summary['shaker_version']} (runs: {p['engine_version']})"


def main():
    (oa, fa, sa), (ob, fb, sb) = load(sys.argv[1]), load(sys.argv[2])
    print("# The study at two moduli")
    print()
    print(
        "Every point of the study at E = 2e9 Pa, dt = 2e-6 s (A: workflows/plati2020_e2e9.toml, the "
        "setting before the three-bed convergence study) and at E = 2e10 Pa, dt = 1.25e-6 s (B: "
        "workflows/plati2020.toml, the current choice), 40 s each. A point has the same seed in "
        "both, so the same insertion, which settles and shakes with each setting's contact law "
        "and step: the two are independent realisations. Regenerate: `make modulus`."
    )
    print()
    print(f"A: {provenance(sa)}; B: {provenance(sb)}.")
    print()
    print(
        "Levels and variances: `shaker observables` (after 0.5 s of shaking, 20 blocks, batch "
        "means); fits: the study's fit stage (two-OU of Omega_I and Omega_ring, tracer3 of the "
        "blade's omega). distance = (B - A) / sqrt(se_A^2 + se_B^2); `<= k`: an error is a lower "
        "bound (`s.e. >=`, or kurtosis > 10), so the distance is at most k. One run's batch "
        "errors are smaller than the spread between runs (convergence.md: 2x for the KE), so "
        "distances up to ~4 are what two realisations of one setting give."
    )
    print()
    print("| point | observable | A: E = 2e9 Pa | B: E = 2e10 Pa | B/A | distance [s.e.] |")
    print("|---|---|---|---|---|---|")
    for point, pb in ob.items():
        pa = oa.get(point)
        if pa is None:
            continue
        rows = [
            ("KE [J]", level(pa, "kinetic_energy"), level(pb, "kinetic_energy")),
            ("bed height [m]", level(pa, "bed_height"), level(pb, "bed_height")),
        ]
        for series, name in [
            ("omega", "var(Omega)"),
            ("omega_i", "var(Omega_I)"),
            ("omega_ring", "var(Omega_ring)"),
            ("blade", "var(omega), blade"),
        ]:
            rows.append((name + " [s^-2]", variance(pa, series), variance(pb, series)))
        for series, name in [("omega_ring", "Omega_ring"), ("omega_i", "Omega_I")]:
            for param, unit in [("tau1", "s"), ("q1", "s^-2")]:
                rows.append(
                    (f"{name} {param} [{unit}]", two_ou(pa, series, param), two_ou(pb, series, param))
                )
        ka = pa["series"].get("blade", {}).get("kurtosis", 0.0)
        kb = pb["series"].get("blade", {}).get("kurtosis", 0.0)
        for param, unit in [("tau", "s"), ("alpha", "s^-1"), ("tau2", "s")]:
            rows.append(
                (
                    f"tracer {param} [{unit}]",
                    tracer(fa, point, param, ka),
                    tracer(fb, point, param, kb),
                )
            )
        for name, a, b in rows:
            if a is None and b is None:
                continue
            ratio, dist = compare(a, b)
            sa_, sb_ = (fmt(a) if a else "-"), (fmt(b) if b else "-")
            print(f"| {point} | {name} | {sa_} | {sb_} | {ratio} | {dist} |")


if __name__ == "__main__":
    main()
