#!/usr/bin/env python3
"""Coverage study of `proprio identify` (issue 22's targets, docs/identify.md "Coverage").

For each seed: `proprio simulate` writes a synthetic recording of the built-in bar standing under
gravity with its own material (the truth), `proprio identify --stage dynamic` fits it from a prior
30-60 % wrong, and the result is checked against the truth: E within 2 %, rho within 5 %, the first
two modal damping ratios within 5 %, and whether each 95 % interval covers the true value.

    bench/codegen/identify_coverage.py --proprio build/proprio --seeds 1000 20 --work /tmp/coverage \
        [--case seg0] [--force-cutoff 5]

Prints a markdown table (one row per seed) and a summary; --json FILE writes both. Nothing here is
tuned: the recording's options are the ones docs/identify.md states, and the seeds are the caller's.
"""
import argparse
import json
import math
import os
import re
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
BAR = os.path.join(HERE, "..", "..", "examples", "robots", "bar.yaml")

# The prior: E +50 %, nu 0.3 (truth 0.45), rho -39 %, alpha +60 %, beta -50 %.
PRIOR = {"youngs_modulus": 9.0e5, "poisson_ratio": 0.3, "density": 650.0,
         "rayleigh_mass": 0.8, "rayleigh_stiffness": 0.001}
GRAVITY = "gravity: [0, 0, -9.81]\n"
RECORD = ["--marker-sites", "auto:10", "--marker-noise", "5e-4", "--marker-missing", "0.05", "--camera", "10,0.05"]
NAMES = ["youngs_modulus", "poisson_ratio", "density", "rayleigh_mass", "rayleigh_stiffness"]


def read_truth(text):
    """The built-in bar's material block: E, nu, rho and the Rayleigh coefficients."""
    def num(key):
        m = re.search(r"^\s*" + key + r":\s*([0-9.eE+-]+)", text, re.M)
        return float(m.group(1))
    m = re.search(r"rayleigh:\s*\{mass:\s*([0-9.eE+-]+),\s*stiffness:\s*([0-9.eE+-]+)\}", text)
    return {"youngs_modulus": num("youngs_modulus"), "poisson_ratio": num("poisson_ratio"),
            "density": num("density"), "rayleigh_mass": float(m.group(1)), "rayleigh_stiffness": float(m.group(2))}


def with_material(text, p):
    text = re.sub(r"(youngs_modulus:\s*)[0-9.eE+-]+", r"\g<1>%r" % p["youngs_modulus"], text)
    text = re.sub(r"(poisson_ratio:\s*)[0-9.eE+-]+", r"\g<1>%r" % p["poisson_ratio"], text)
    text = re.sub(r"(density:\s*)[0-9.eE+-]+", r"\g<1>%r" % p["density"], text)
    return re.sub(r"rayleigh:\s*\{[^}]*\}", "rayleigh: {mass: %r, stiffness: %r}" % (p["rayleigh_mass"], p["rayleigh_stiffness"]), text)


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("failed: %s\n%s%s" % (" ".join(cmd), r.stdout, r.stderr))
    return r.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--proprio", required=True, help="the proprio program")
    ap.add_argument("--seeds", nargs=2, type=int, metavar=("FIRST", "COUNT"), default=[1000, 20])
    ap.add_argument("--work", required=True, help="folder for the records and fits")
    ap.add_argument("--case", default="seg0", help="the contact case the random force presses")
    ap.add_argument("--force-cutoff", default="5", help="the force's band (Hz)")
    ap.add_argument("--force-highpass", help="also high-pass the force here (Hz): a band-pass record")
    ap.add_argument("--force-rms", help="the force's RMS (N); default simulate's automatic one")
    ap.add_argument("--duration", default="5", help="the record's length (s)")
    ap.add_argument("--stage", default="dynamic", help="identify's --stage")
    ap.add_argument("--start-at-truth", action="store_true",
                    help="identify from the true material instead of the prior (whether a fit from the prior ends in another minimum: compare marker_rms_m)")
    ap.add_argument("--json", help="also write the rows and the summary here")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    base = open(BAR).read()
    truth = read_truth(base)
    truth_file, prior_file = os.path.join(a.work, "bar_truth.yaml"), os.path.join(a.work, "bar_prior.yaml")
    open(truth_file, "w").write(base + GRAVITY)
    open(prior_file, "w").write(with_material(base, truth if a.start_at_truth else PRIOR) + GRAVITY)
    # True modal damping: zeta_i = alpha / (2 omega_i) + beta omega_i / 2 at the true model's modes.
    modes = json.loads(run([a.proprio, "modes", truth_file, "--count", "4", "--json"]))
    freqs = modes["frequencies_hz"]
    zeta = [truth["rayleigh_mass"] / (4 * math.pi * f) + truth["rayleigh_stiffness"] * math.pi * f for f in freqs]
    # The modes come in equal pairs (a round bar): the first two distinct ones.
    distinct = [0] + [i for i in range(1, len(freqs)) if abs(freqs[i] - freqs[i - 1]) > 1e-3 * freqs[i]]
    rows = []
    print("| seed | E error | rho error | nu | zeta_1 error | zeta_2 error | intervals covering | wall (CPU) s |")
    print("|---|---|---|---|---|---|---|---|")
    for seed in range(a.seeds[0], a.seeds[0] + a.seeds[1]):
        rec, fit = os.path.join(a.work, "rec%d" % seed), os.path.join(a.work, "fit%d" % seed)
        markers, log, force = (os.path.join(rec, n) for n in ("markers.csv", "log.csv", "force.csv"))
        run([a.proprio, "simulate", truth_file, "--seed", str(seed), "--out", rec, "--markers", markers,
             "--sensor-log", log, "--force-log", force, "--case", a.case, "--force-cutoff", a.force_cutoff,
             "--duration", a.duration] + RECORD
            + (["--force-highpass", a.force_highpass] if a.force_highpass else [])
            + (["--force-rms", a.force_rms] if a.force_rms else []))
        t0, c0 = time.time(), resource.getrusage(resource.RUSAGE_CHILDREN)
        run([a.proprio, "identify", prior_file, "--markers", markers, "--marker-sites", markers + ".sites",
             "--inputs", log, "--force-log", force, "--case", a.case, "--stage", a.stage, "--out", fit, "--json"])
        wall = time.time() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
        report = json.load(open(os.path.join(fit, "report.json")))
        par = report["parameters"]
        row = {"seed": seed, "wall_s": wall, "cpu_s": cpu, "marker_rms_m": report["marker_rms_m"]}
        covered, informed = 0, 0
        for n in NAMES:
            p = par[n]
            row[n] = {"value": p["value"], "identifiable": p["identifiable"], "ci95": p["ci95"],
                      "covers": bool(p["ci95"]) and p["ci95"][0] <= truth[n] <= p["ci95"][1]}
            if p["identifiable"] and p["ci95"]:
                informed += 1
                covered += row[n]["covers"]
        got = [m["damping_ratio"] for m in report["modal_damping"]]
        row["zeta_error"] = [got[i] / zeta[i] - 1 for i in distinct[:2]] if len(got) >= max(distinct[:2]) + 1 else []
        row["E_error"] = par["youngs_modulus"]["value"] / truth["youngs_modulus"] - 1
        row["rho_error"] = par["density"]["value"] / truth["density"] - 1
        row["covered"], row["informed"] = covered, informed
        row["all_covered"] = covered == informed
        row["targets_met"] = (abs(row["E_error"]) <= 0.02 and abs(row["rho_error"]) <= 0.05
                              and all(abs(z) <= 0.05 for z in row["zeta_error"]))
        rows.append(row)
        nu = par["poisson_ratio"]
        nu_text = ("%.3f" % nu["value"]) if nu["identifiable"] else "held %.2f" % nu["value"]
        held = ", ".join(n for n in ("rayleigh_mass", "rayleigh_stiffness") if not par[n]["identifiable"])
        print("| %d | %+.2f %% | %+.2f %% | %s | %s | %s | %d of %d%s | %.0f (%.0f) |" % (
            seed, 100 * row["E_error"], 100 * row["rho_error"], nu_text,
            *["%+.1f %%" % (100 * z) for z in (row["zeta_error"] + [float("nan")] * 2)[:2]],
            covered, informed, (" (held " + held + ")") if held else "", wall, cpu), flush=True)
    n = len(rows)
    walls = sorted(r["wall_s"] for r in rows)
    summary = {
        "seeds": [a.seeds[0], a.seeds[0] + n - 1],
        "E_within_2pc": sum(abs(r["E_error"]) <= 0.02 for r in rows),
        "E_covers": sum(r["youngs_modulus"]["covers"] for r in rows),
        "rho_within_5pc": sum(abs(r["rho_error"]) <= 0.05 for r in rows),
        "rho_covers": sum(r["density"]["covers"] for r in rows),
        "zeta1_within_5pc": sum(len(r["zeta_error"]) > 0 and abs(r["zeta_error"][0]) <= 0.05 for r in rows),
        "zeta2_within_5pc": sum(len(r["zeta_error"]) > 1 and abs(r["zeta_error"][1]) <= 0.05 for r in rows),
        "alpha_identifiable": sum(r["rayleigh_mass"]["identifiable"] for r in rows),
        "beta_identifiable": sum(r["rayleigh_stiffness"]["identifiable"] for r in rows),
        "median_wall_s": walls[n // 2],
        "max_cpu_s": max(r["cpu_s"] for r in rows),
        "all_intervals_cover": sum(r["all_covered"] for r in rows),
        "targets_met": sum(r["targets_met"] for r in rows),
        "nu_identifiable": sum(r["poisson_ratio"]["identifiable"] for r in rows),
        "worst_E_error": max(abs(r["E_error"]) for r in rows),
        "worst_rho_error": max(abs(r["rho_error"]) for r in rows),
        "worst_zeta_error": max((abs(z) for r in rows for z in r["zeta_error"]), default=float("nan")),
        "max_wall_s": max(r["wall_s"] for r in rows),
        "true_zeta": [zeta[i] for i in distinct[:2]],
    }
    print("\nof %d seeds: every interval covers the truth on %d; E, rho and damping targets met on %d; "
          "nu identifiable on %d; worst |E error| %.2f %%, |rho error| %.2f %%, |zeta error| %.1f %%; slowest fit %.0f s"
          % (n, summary["all_intervals_cover"], summary["targets_met"], summary["nu_identifiable"],
             100 * summary["worst_E_error"], 100 * summary["worst_rho_error"], 100 * summary["worst_zeta_error"],
             summary["max_wall_s"]))
    print("E within 2 %% %d, covers %d; rho within 5 %% %d, covers %d; zeta_1 within 5 %% %d, zeta_2 %d; "
          "alpha identifiable %d, beta %d; wall median %.0f s, max %.0f s; CPU max %.0f s"
          % (summary["E_within_2pc"], summary["E_covers"], summary["rho_within_5pc"], summary["rho_covers"],
             summary["zeta1_within_5pc"], summary["zeta2_within_5pc"], summary["alpha_identifiable"],
             summary["beta_identifiable"], summary["median_wall_s"], summary["max_wall_s"], summary["max_cpu_s"]))
    if a.json:
        json.dump({"rows": rows, "summary": summary, "truth": truth, "prior": PRIOR}, open(a.json, "w"), indent=1)


if __name__ == "__main__":
    main()
