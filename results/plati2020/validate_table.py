"""The validation table of README.md from the committed validate.json files.

Usage: python3 results/plati2020/validate_table.py DIR [DIR ...] (each DIR holds validate.json)
       python3 results/plati2020/validate_table.py --native DIR0 DIR [DIR ...]
       python3 results/plati2020/validate_table.py --length BAND DIR [DIR ...]
Per check: LAMMPS (a) against native (b) as the relative difference, its size in combined s.e.
and the half width of the pass band relative to b (4 s.e.); PSD ratios as P_a/P_b and the
band's half width. `*`: an error is the longer blocks' (not converged, a lower bound).
With --native: the native records' levels (b) of each DIR against DIR0's, for runs of the
native engine with and without a diagnostic: relative difference and its size in combined s.e.
With --length BAND (e.g. 0.3): per check, the span of statistics [s] at which its pass band
would be +-BAND (relative), T (band / BAND)^2 from the record's span T, the errors scaling as
1/sqrt(T): `>=` where an error is the longer blocks' (a lower bound, so is the length), `~`
for the PSD bands (their lower edge, 1/T_block, moves with T), `never` for the quarter-block
MSD (its lag grows with T and its band does not narrow).
"""
import json
import re
import sys

# a key ending in LAST picks the last check of that prefix (the MSD at the quarter-block lag,
# after the fixed lags; records before shaker 0.4.7 have only that one)
LAST = "<last>"
ROWS = [
    ("KE", "ke/mean"),
    ("bed height", "bed_height/mean"),
    ("var(Omega_I)", "omega_i/variance"),
    ("Omega_I PSD, low band", "omega_i/psd-ratio-low"),
    ("Omega_I PSD, high band", "omega_i/psd-ratio-high"),
    ("Omega_I MSD, 10 ms", "omega_i/msd@1.000e-2s"),
    ("Omega_I MSD, 0.1 s", "omega_i/msd@1.000e-1s"),
    ("Omega_I MSD, quarter block", "omega_i/msd@" + LAST),
    ("var(Omega_ring)", "omega_ring/variance"),
    ("Omega_ring PSD, low band", "omega_ring/psd-ratio-low"),
    ("Omega_ring PSD, high band", "omega_ring/psd-ratio-high"),
    ("Omega_ring MSD, 10 ms", "omega_ring/msd@1.000e-2s"),
    ("Omega_ring MSD, 0.1 s", "omega_ring/msd@1.000e-1s"),
    ("var(Omega)", "omega/variance"),
    ("Omega PSD, low band", "omega/psd-ratio-low"),
    ("blade omega variance", "blade/variance"),
    ("blade PSD, low band", "blade/psd-ratio-low"),
    ("blade PSD, high band", "blade/psd-ratio-high"),
    ("blade MSD, 10 ms", "blade/msd@1.000e-2s"),
    ("blade MSD, 0.1 s", "blade/msd@1.000e-1s"),
]


def pct(x, sign):
    """Two decimals below 10 %, none above."""
    return f"{x:{sign}.2f}" if abs(x) < 10 else f"{x:{sign}.0f}"


def cell(c):
    z = 4.0  # report::validate::Z_TOL
    star = "*" if "not converged" in c["detail"] else ""
    if "psd-ratio" in c["name"]:
        text = f"{c['measured']:.2f}, +-{c['tolerance']:.2f}{star}"
    else:
        b = float(re.search(r"b = ([-0-9.e]+) ±", c["detail"]).group(1))
        rel, nse = c["measured"] / b, z * c["measured"] / c["tolerance"]
        band = 100 * c["tolerance"] / b
        text = f"{pct(100 * rel, '+')} %, {nse:+.1f} s.e., +-{pct(band, '')} %{star}"
    return text if c["pass"] else f"**{text} FAIL**"


def find(run, key):
    """The check of ROWS key `key` in a run (the last of its prefix for a LAST key), or None."""
    c = [c for c in run["checks"] if c["name"].startswith("bulk/lammps/" + key.removesuffix(LAST))]
    pick = c[-1:] if key.endswith(LAST) else c[:1]
    return pick[0] if pick else None


def levels(v, key):
    """(a, se_a, b, se_b, converged) of the check bulk/lammps/KEY of a validate.json."""
    c = find(v, key)
    m = re.search(r"a = ([-0-9.e]+) ± ([-0-9.e]+), b = ([-0-9.e]+) ± ([-0-9.e]+)", c["detail"])
    return [float(x) for x in m.groups()] + ["not converged" not in c["detail"]]


def native(dirs):
    runs = [json.load(open(f"{d}/validate.json")) for d in dirs]
    print("| native level | " + " | ".join(f"{d} vs {dirs[0]}" for d in dirs[1:]) + " |")
    print("|---" * len(dirs) + "|")
    for label, key in ROWS[:2]:
        _, _, b0, s0, c0 = levels(runs[0], key)
        cells = []
        for v in runs[1:]:
            _, _, b, s, c = levels(v, key)
            star = "" if c and c0 else "*"
            d = b - b0
            cells.append(f"{pct(100 * d / b0, '+')} %, {d / (s * s + s0 * s0) ** 0.5:+.1f} s.e.{star}")
        print(f"| {label} | " + " | ".join(cells) + " |")


def band_of(c):
    """The half width of the pass band relative to b (PSD ratios: the band itself)."""
    if "psd-ratio" in c["name"]:
        return c["tolerance"]
    b = float(re.search(r"b = ([-0-9.e]+) ±", c["detail"]).group(1))
    return c["tolerance"] / abs(b)


def length(target, dirs):
    runs = [json.load(open(f"{d}/validate.json")) for d in dirs]
    print(f"| observable | " + " | ".join(f"{d}: band, span for +-{100 * target:.0f} %" for d in dirs) + " |")
    print("|---" * (len(dirs) + 1) + "|")
    for label, key in ROWS[2:]:  # the fluctuating series (the levels' bands are ~1 %)
        cells = []
        for v in runs:
            bl = v["blocking"]
            span = 20 * bl["block"] * bl["dt"]  # report::validate::BLOCKS
            c = find(v, key)
            if c is None:
                cells.append("-")
                continue
            band = band_of(c)
            if key.endswith(LAST):
                need = "never"
            else:
                mark = ">=" if "not converged" in c["detail"] else ("~" if "psd-ratio" in key else "")
                need = f"{mark}{span * (band / target) ** 2:.0f} s"
            cells.append(f"+-{pct(100 * band, '')} %, {need}")
        if any(x != "-" for x in cells):
            print(f"| {label} | " + " | ".join(cells) + " |")


def main(dirs):
    runs = [json.load(open(f"{d}/validate.json")) for d in dirs]
    print("| observable | " + " | ".join(dirs) + " |")
    print("|---" * (len(dirs) + 1) + "|")
    for label, key in ROWS:
        cells = []
        for v in runs:
            c = find(v, key)
            cells.append(cell(c) if c else "-")
        if any(x != "-" for x in cells):
            print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--native"]:
        native(sys.argv[2:])
    elif sys.argv[1:2] == ["--length"]:
        length(float(sys.argv[2]), sys.argv[3:])
    else:
        main(sys.argv[1:])
