#!/usr/bin/python3
"""The speed-accuracy trade: how the kick interval (K kicks per Enskog mean free time), the kick
scheme (synchronous or Poisson), N and the run length move the measured values and their error
bars, against the cost. Prints markdown tables (docs/performance.md).

    bench/speed_accuracy.py BUILD/kickgas [--alpha 0.3] [--phi 0.2]
"""
import argparse
import json
import os
import subprocess
import tempfile
import time

NAMES = ["T_over_TE", "omega_over_omegaE", "energy_balance", "R0", "b_coll"]


def run(kickgas, tmp, extra):
    out = os.path.join(tmp, "s.json")
    cmd = [kickgas, "run", "--quiet", "--seed", "5", "--batches", "10", "--equilibration", "30",
           "--observables", "collisional,recollisions", "--summary-json", out,
           "--collapse-guard", "rotation-no-recollision"] + extra
    t0 = time.time()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, check=True)
    wall = time.time() - t0
    with open(out) as f:
        p = json.load(f)["points"][0]
    return p, wall


def cell(obs, name):
    o = obs.get(name)
    if not o or o["mean"] is None:
        return "-"
    return f"{o['mean']:.4f} ± {o['stderr']:.4f}" if o["stderr"] is not None else f"{o['mean']:.4f}"


def table(title, rows):
    print(f"\n### {title}\n")
    print("| setting | " + " | ".join(NAMES) + " | wall s | coll/s |")
    print("|---|" + "---|" * (len(NAMES) + 2))
    for label, p, wall in rows:
        rate = p.get("performance", {}).get("collisions_per_second")
        speed = f"{rate / 1e6:.3f} M" if rate else "-"
        print(f"| {label} | " + " | ".join(cell(p["observables"], n) for n in NAMES) +
              f" | {wall:.1f} | {speed} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("kickgas")
    ap.add_argument("--alpha", default="0.3")
    ap.add_argument("--phi", default="0.2")
    a = ap.parse_args()
    if not (os.path.isfile(a.kickgas) and os.access(a.kickgas, os.X_OK)):
        ap.error(f"{a.kickgas}: not an executable (the kickgas binary, e.g. build/kickgas)")
    base = ["--alpha", a.alpha, "--phi", a.phi]
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        for scheme in ["synchronous", "poisson"]:
            for K in [1, 10, 100, 300]:
                p, w = run(a.kickgas, tmp, base + ["--N", "1000", "--production", "300",
                                                    "--kicks-per-collision", str(K), "--kick-scheme", scheme])
                rows.append((f"{scheme} K={K}", p, w))
        table(f"Kick interval and scheme (alpha = {a.alpha}, phi = {a.phi}, N = 1000, 300 collisions/particle)", rows)
        rows = []
        for N in [250, 1000, 4000]:
            p, w = run(a.kickgas, tmp, base + ["--N", str(N), "--production", "300", "--kicks-per-collision", "30"])
            rows.append((f"N={N}", p, w))
        table(f"System size (K = 30, 300 collisions/particle)", rows)
        rows = []
        for prod in [100, 300, 1000]:
            p, w = run(a.kickgas, tmp, base + ["--N", "1000", "--production", str(prod), "--kicks-per-collision", "30"])
            rows.append((f"{prod} coll/particle", p, w))
        table("Run length (K = 30, N = 1000): error bars shrink as 1/sqrt(length)", rows)


if __name__ == "__main__":
    main()
