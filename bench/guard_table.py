#!/usr/bin/python3
"""Measures what each collapse guard does to omega/omega_E, B00, <b> and R0 at alpha = 0, 0.1,
0.3 and phi = 0.05, 0.2, and prints the markdown table of docs/collapse-guards.md.

    bench/guard_table.py BUILD/kickgas [--N 1000] [--production 300] [--K 50]
"""
import argparse
import json
import os
import subprocess
import tempfile

GUARDS = [
    ("none", []),
    ("rotation", ["--collapse-guard", "rotation"]),
    ("rotation-no-recollision", ["--collapse-guard", "rotation-no-recollision"]),
    ("velocity-cutoff", ["--collapse-guard", "velocity-cutoff", "--velocity-cutoff", "0.05"]),
    ("tc", ["--collapse-guard", "tc", "--tc-time", "1e-4"]),
    ("viscoelastic", ["--collapse-guard", "viscoelastic", "--velocity-cutoff", "0.05"]),
]


def fmt(obs, name, digits=3):
    if name not in obs or obs[name]["mean"] is None:
        return "-"
    m, s = obs[name]["mean"], obs[name]["stderr"]
    return f"{m:.{digits}f} ± {s:.{digits}f}" if s is not None else f"{m:.{digits}f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("kickgas")
    ap.add_argument("--N", type=int, default=1000)
    ap.add_argument("--production", type=float, default=300)
    ap.add_argument("--K", type=float, default=50)
    args = ap.parse_args()
    if not (os.path.isfile(args.kickgas) and os.access(args.kickgas, os.X_OK)):
        ap.error(f"{args.kickgas}: not an executable (the kickgas binary, e.g. build/kickgas)")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for guard, extra in GUARDS:
            out = os.path.join(tmp, f"{guard}.json")
            cmd = [args.kickgas, "run", "--alpha", "0,0.1,0.3", "--phi", "0.05,0.2", "--N", str(args.N),
                   "--production", str(args.production), "--equilibration", "30", "--batches", "10",
                   "--kicks-per-collision", str(args.K), "--seed", "11", "--quiet",
                   "--observables", "moments,collisional,recollisions", "--summary-json", out] + extra
            subprocess.run(cmd, stdout=subprocess.DEVNULL, check=False)
            with open(out) as f:
                for p in json.load(f)["points"]:
                    obs = p["observables"]
                    status = "collapse (error)" if p.get("errors") else "ran"
                    rows.append((p["alpha"], p["phi"], guard, status, fmt(obs, "omega_over_omegaE"),
                                 fmt(obs, "B_0_0_cut0p1"), fmt(obs, "b_coll"), fmt(obs, "R0")))
    print(f"N = {args.N}, K = {args.K} kicks per Enskog mean free time, production {args.production} "
          f"collisions per particle, 1 replica, 10 batches (errors: batch means).\n")
    print("| alpha | phi | guard | outcome | omega/omega_E | B00 | <b> | R0 |")
    print("|---|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r[1], r[0], [g for g, _ in GUARDS].index(r[2]))):
        print("| " + " | ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in r) + " |")


if __name__ == "__main__":
    main()
