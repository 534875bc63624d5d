#!/usr/bin/python3
"""Expected cost of a scan table in core-hours.

    jobs/cost.py TABLE [TABLE ...] [--config INI] [--rate-K10 COLLISIONS_PER_S] [--ntasks N]

Model (docs/jobs.md, "Cost"): a replica simulates (equilibration + production) x N pair
collisions ("collisions per particle" is pair collisions / N, as kickgas counts them). With the
explicit engine (the default) each pair collision costs T_COLL plus T_KICK(K, phi) for each of
the 2 K / (omega/omega_E) particle-kicks that come with it (K kicks of all N particles per
Enskog mean free time against N omega/2 collisions), with omega/omega_E = 1, which errs on the
safe side (it is 1 to 7 in the paper's scans). The cost of a kick falls with K (the pair list,
prepared windows and the vectorised pass take over): T_KICK at phi = 0.2 is interpolated in
log K through 36 ns at K <= 10, 15 ns at 100 and 5 ns at K >= 1000, and grows as
sqrt(0.2 / phi) below phi = 0.2 (a longer kick interval, more cell crossings per kick). With
the bridge engine (--engine bridge) a pair collision costs T_BRIDGE(K) = 3.3 us + 0.9 us
log10(K / 1000) (at least its K = 10 value): its kicks are not drawn one by one. So

    core-hours = sum over rows of  points x replicas x (equilibration + production) x N
                                   x seconds per pair collision / 3600

with points = (number of alphas) x (number of phis) of the row. The constants were fitted to 13
runs with every observable of paper.ini (N = 5041, alpha 0 and 0.5, phi 0.05 and 0.2, K = 10
to 10^4, both engines: within 5 % of each on the unsafe side, docs/jobs.md). Options come from the row's extra columns, else the config (--config, the table's "#config:"
line, or TABLE.ini), else kickgas's defaults. --rate-K10 calibrates the model to your machine:
give the collisions_per_second of a short explicit K = 10 run at phi = 0.2 (kickgas run ...
--production 20 prints it as coll/s), and every cost is scaled so that the model's rate there
matches it. The collapse guards and recollision-dominated dynamics at small alpha can slow a
run down.
"""
import argparse
import math
import os
import shlex
import sys

DEFAULTS = {"N": 1000.0, "kicks-per-collision": 10.0, "equilibration": 50.0, "production": 200.0}
ENGINES = ("explicit", "noise-path", "bridge")
T_COLL = 0.6e-6  # s per pair collision, explicit engine (collisions, crossings, observables)
T_KICK = ((10.0, 36e-9), (100.0, 15e-9), (1000.0, 5e-9))  # s per particle-kick at phi = 0.2, by K
T_BRIDGE = (3.3e-6, 0.9e-6)  # bridge engine: s per pair collision at K = 1000, and per decade of K


def seconds_per_kick(K, phi):
    """Cost of one particle-kick of the explicit engine: T_KICK interpolated in log K, times
    sqrt(0.2 / phi) below phi = 0.2."""
    (k0, t0), (k1, t1), (k2, t2) = T_KICK
    if K <= k0:
        t = t0
    elif K >= k2:
        t = t2
    else:
        (ka, ta), (kb, tb) = ((k0, t0), (k1, t1)) if K <= k1 else ((k1, t1), (k2, t2))
        f = math.log(K / ka) / math.log(kb / ka)
        t = ta + f * (tb - ta)
    return t * math.sqrt(0.2 / min(phi, 0.2))


def seconds_per_collision(K, phi=0.2, engine="explicit", scale=1.0):
    """Cost of one pair collision with its 2 K particle-kicks (omega/omega_E = 1)."""
    if engine == "bridge":
        return scale * (T_BRIDGE[0] + T_BRIDGE[1] * math.log10(max(K, 10.0) / 1000.0))
    # (The noise-path engine has the explicit engine's cost or more: docs/performance.md.)
    return scale * (T_COLL + 2.0 * K * seconds_per_kick(K, phi))


def read_ini(path):
    out = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if "=" in line:
                k, v = (x.strip() for x in line.split("=", 1))
                out[k] = v
    return out


def table_config(table):
    with open(table) as f:
        for line in f:
            s = line.strip()
            if s.startswith("#") and s[1:].strip().startswith("config:"):
                return os.path.join(os.path.dirname(os.path.abspath(table)), s[1:].strip()[7:].strip().split()[0])
    ini = table[:-4] + ".ini" if table.endswith(".tsv") else None
    return ini if ini and os.path.exists(ini) else None


def rows(table):
    with open(table) as f:
        for line in f:
            s = line.strip()
            if s and not s.startswith("#"):
                yield s.split()


def row_cost(fields, common, scale):
    alphas, phis, replicas = fields[0].split(","), fields[1].split(","), int(fields[2])
    if replicas < 1:
        raise ValueError(f"replicas {replicas}: must be at least 1")
    opts = dict(DEFAULTS)
    opts.update({k: float(v) for k, v in common.items() if k in DEFAULTS})
    opts["engine"] = common.get("engine", "explicit")
    extra = shlex.split(" ".join(fields[5:]))
    for i, tok in enumerate(extra):
        if tok.startswith("--") and i + 1 < len(extra):
            if tok[2:] in DEFAULTS:
                opts[tok[2:]] = float(extra[i + 1])
            elif tok == "--engine":
                opts["engine"] = extra[i + 1]
    if opts["engine"] not in ENGINES:
        raise ValueError(f"--engine {opts['engine']}: must be one of {', '.join(ENGINES)}")
    per_point = replicas * (opts["equilibration"] + opts["production"]) * opts["N"]
    seconds = sum(len(alphas) * per_point * seconds_per_collision(opts["kicks-per-collision"], float(phi),
                                                                  opts["engine"], scale) for phi in phis)
    points = len(alphas) * len(phis)
    return points * per_point, points * replicas, seconds / 3600.0, opts


def main(argv=None):
    ap = argparse.ArgumentParser(description="Expected cost of scan tables in core-hours.")
    ap.add_argument("tables", nargs="+")
    ap.add_argument("--config", help="INI with the common options (default: from the table)")
    ap.add_argument("--rate-K10", type=float, default=None,
                    help="your machine's pair collisions per second per core at K = 10 (calibrates the model)")
    ap.add_argument("--ntasks", type=int, default=1, help="ranks per array task, for the wall time")
    a = ap.parse_args(argv)
    if a.rate_K10 is not None and not a.rate_K10 > 0.0:
        ap.error(f"--rate-K10 {a.rate_K10}: must be a positive number of collisions per second")
    if a.ntasks < 1:
        ap.error(f"--ntasks {a.ntasks}: must be at least 1")
    for path in a.tables + ([a.config] if a.config else []):
        if not os.path.isfile(path):
            ap.error(f"{path}: no such file")
    # The model's explicit K = 10 rate at phi = 0.2 is 1 / seconds_per_collision(10).
    scale = 1.0 if a.rate_K10 is None else 1.0 / (a.rate_K10 * seconds_per_collision(10.0))
    grand = 0.0
    for table in a.tables:
        cfg = a.config or table_config(table)
        common = read_ini(cfg) if cfg else {}
        print(f"{table} (options: {cfg or 'kickgas defaults'})")
        print(f"  {'alphas':<12}{'phis':<10}{'R':>4}{'N':>7}{'K':>6}{'engine':>9}{'coll/replica':>14}{'core-h':>9}"
              f"{'wall-h':>8}")
        total = 0.0
        for number, fields in enumerate(rows(table)):
            try:
                coll, reps, ch, o = row_cost(fields, common, scale)
            except (IndexError, ValueError) as err:
                ap.error(f"{table}, row {number} ({' '.join(fields)}): expected 'alphas phis replicas "
                         f"first_replica seed [options]' with numbers ({err})")
            wall = ch / min(a.ntasks, reps)
            total += ch
            print(f"  {fields[0]:<12}{fields[1]:<10}{fields[2]:>4}{o['N']:>7.0f}{o['kicks-per-collision']:>6g}"
                  f"{o['engine']:>9}{coll / reps:>14.3g}{ch:>9.3f}{wall:>8.3f}")
        print(f"  total {total:.2f} core-hours")
        grand += total
    if len(a.tables) > 1:
        print(f"all tables: {grand:.2f} core-hours")
    return 0


if __name__ == "__main__":
    sys.exit(main())
