#!/usr/bin/python3
"""Writes a synthetic kickgas result file (the HDF5 layout of docs/output-format.md) for testing
the analysis without a simulation.

    make_fake_result.py OUT.h5 [--alpha 0.1,0.3,...] [--phi 0.05,0.2] [--N 1000] [--replicas 2]
                        [--batches 8] [--thermo-only] [--seed 1]

The values are NOT physics: they are smooth functions of alpha shaped after the paper's figures
(T/T_E somewhat above 1, omega/omega_E rising steeply towards 5.6, B_00 diverging, grazing
collisions at small alpha, ...) around the kinetic-theory values of analysis/kinetic_theory.py,
with Gaussian batch noise. Histograms are multinomial samples of such distorted distributions.
Every observable mean and standard error is computed from its own series exactly as the C++
code does (plain mean over all batches of all replicas, sample standard deviation / sqrt(n)),
so tests can check the reader against the series.
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "analysis"))
import kinetic_theory as kt  # noqa: E402


HEAVY = "heavy tail: <1/|g.n|>_coll has infinite variance even under molecular chaos (synthetic note)"


def _interp_recollisions(alpha, column):
    a = np.array(sorted(kt.PAPER_RECOLLISIONS))
    v = np.array([kt.PAPER_RECOLLISIONS[x][column] for x in a]) / 100.0
    return float(np.interp(alpha, a, v))


def model_values(alpha, phi, d):
    """Synthetic 'true' means of every observable at (alpha, phi)."""
    e = 1.0 - alpha
    chiE = float(kt.chi_E(phi, d))
    a2t = float(kt.a2_sonine(alpha, d))
    T = 1.0 + 0.4 * e ** 1.5
    w = math.sqrt(T) * (1.0 + 4.0 * e ** 4)
    v = {}
    driven = alpha < 1.0
    v["T"] = T
    v["omega"] = w * float(kt.omegaE(1.0, phi, d))
    if driven:
        v["T_over_TE"] = T
        v["omega_over_omegaE"] = w
        v["energy_balance"] = 1.0
    v["omega_over_omegaE_T"] = w / math.sqrt(T)
    v["Z"] = float(kt.Z_E(alpha, phi, d)) * (1.0 + 0.03 * e)
    v["a2"] = a2t + 0.05 * e ** 2
    B = {}
    for n in range(5):
        for m in range(5):
            B[(n, m)] = 1.0 + 2.0 * e ** 2 / (1.0 + n + m) ** 1.5
    B[(0, 0)] = 1.0 + 30.0 * e ** 3
    B[(1, 1)] = w
    B[(3, 3)] = 1.0
    for (n, m), b in B.items():
        v[f"B_{n}_{m}"] = b
        v[f"b_{n}_{m}"] = b * T ** (-0.5 * n)
    v["g2_coll"] = float(kt.coll_g_squared(a2t, d)) - 2.2 * e ** 2
    v["G2_coll"] = float(kt.coll_G_squared(a2t, d))
    v["gstar2_coll"] = v["g2_coll"] - (1.0 - alpha ** 2) * 2.0 * (1.0 - 0.5 * e)
    v["c1sq_coll"] = float(kt.coll_c1_squared(a2t, d)) - 0.55 * e ** 2
    v["c1c2_coll"] = float(kt.coll_c1_dot_c2(a2t, d)) + 0.55 * e ** 2
    v["c1starc2star_coll"] = float(kt.coll_c1star_dot_c2star(alpha, a2t, d)) + 0.3 * e ** 2
    v["cos_psi12_coll"] = kt.COS_PSI12_MC[d] + 0.73 * e ** 2
    v["psi12_deg_coll"] = kt.PSI12_DEG_MC[d] - 47.0 * e ** 2
    v["b_coll"] = kt.coll_impact_parameter(d) + 0.25 * e ** 3
    v["sqrt1mb2_coll"] = kt.coll_abs_cos_theta(d) - 0.2 * e ** 3
    v["c1c2_over_g_coll"] = 0.05 * e ** 2
    v["c1c2_over_gcos_coll"] = 0.2 * e ** 2
    Y = chiE * (1.0 + 20.0 * e ** 4)
    ratio = alpha + 0.3 * e ** 2 if driven else 1.0      # Y(-)/Y(+), above alpha
    Yp = 2.0 * Y / (1.0 + ratio)
    v["Y"], v["Y_plus"], v["Y_minus"] = Y, Yp, ratio * Yp
    v["chi_minus"] = chiE * B[(0, 0)]
    v["c1c2_contact"] = 0.3 * e ** 2
    v["c1c2_dyn_minus"] = float(kt.c1_dot_c2_dyn_precollision_from_B(B[(0, 0)], B[(2, 0)], T, d))
    v["c1c2_dyn"] = float(kt.c1_dot_c2_dyn_from_B(B[(0, 0)], B[(2, 0)], B[(2, 2)], T, alpha, d))
    v["R0"] = _interp_recollisions(alpha, 0)
    v["R1"] = _interp_recollisions(alpha, 1)
    v["a3"] = -0.01 * e
    if driven:
        v["Gamma"] = float(kt.Gamma_E(1.0, alpha, phi, d))
    return v


def _noise_scale(name, value):
    if name.startswith("B_0") or name.startswith("b_0") or name == "chi_minus":
        return 0.05 * abs(value) + 0.01
    return 0.01 * abs(value) + 0.002


def _multinomial(rng, probs, total):
    """Counts in the bins and outside them, for bin probabilities `probs` (sum <= 1)."""
    p = np.clip(np.asarray(probs, float), 0.0, None)
    p = np.append(p, max(1.0 - p.sum(), 0.0))
    counts = rng.multinomial(total, p / p.sum())
    return counts[:-1].astype(np.uint64), int(counts[-1])


def _write_histogram(grp, name, edges, counts, underflow=0, overflow=0):
    h = grp.create_group(name)
    h.create_dataset("counts", data=np.asarray(counts, np.uint64))
    h.create_dataset("edges", data=np.asarray(edges, float))
    h.attrs["lo"] = float(edges[0])
    h.attrs["hi"] = float(edges[-1])
    h.attrs["underflow"] = np.uint64(underflow)
    h.attrs["overflow"] = np.uint64(overflow)


def _distribution_histograms(rng, grp, alpha, d, vals, total):
    e = 1.0 - alpha
    a2t = float(kt.a2_sonine(alpha, d))

    def put(name, lo, hi, bins, density):
        edges = np.linspace(lo, hi, bins + 1)
        probs = kt.bin_average(density, edges) * np.diff(edges)
        counts, outside = _multinomial(rng, probs, total)
        _write_histogram(grp, name, edges, counts, overflow=outside)

    s_g = math.sqrt(max(vals["g2_coll"], 0.3) / float(kt.coll_g_squared(a2t, d)))
    put("P_g", 0.0, 6.0, 60, lambda g: kt.P_relative_speed(g / s_g, a2t, d) / s_g)
    put("P_G", 0.0, 3.0, 60, lambda G: kt.P_cm_speed(G, a2t, d))
    s_v = math.sqrt(max(vals["c1sq_coll"], 0.3) / float(kt.coll_c1_squared(0.0, d)))
    put("P_v", 0.0, 4.0, 80, lambda v: kt.P_colliding_speed(v / s_v, d) / s_v)
    p = min(0.5 * e ** 2, 0.9)
    put("P_b", 0.0, 1.0, 50, lambda b: (1.0 - p) * kt.P_impact_parameter(b, d) + p * 30.0 * np.clip(b, 0, 1) ** 29)
    q = min(0.5 * e ** 2, 0.9)
    put("P_cos_psi12", -1.0, 1.0, 50,
        lambda x: (1.0 - q) * kt.P_cos_psi12(x, d) + q * 8.0 * ((1.0 + np.clip(x, -1, 1)) / 2.0) ** 15)
    s_y = max(1.0 - 0.6 * e, 0.2)
    put("P_c1c2", -3.0, 3.0, 120, lambda y: kt.P_c1_dot_c2((y - 0.2 * e ** 2) / s_y, d) / s_y)
    put("f_c", 0.0, 6.0, 120, lambda c: kt.P_speed(c, vals["a2"], d))


ROWS_NOTE = "per-batch rows of 150 bins, r_k = 1 + 0.02 (k + 1/2), k = 0..149"


def _write_arrays(rep, name, rows_per_replica):
    """replicas/arrays/NAME [R, max length] NaN-padded and replicas/array_lengths/NAME [R]."""
    width = max(len(r) for r in rows_per_replica)
    data = np.full((len(rows_per_replica), width), np.nan)
    for k, r in enumerate(rows_per_replica):
        data[k, :len(r)] = r
    rep.require_group("arrays").create_dataset(name, data=data)
    rep.require_group("array_lengths").create_dataset(name, data=np.array([len(r) for r in rows_per_replica], np.int64))


def _pair_arrays(rng, rep, notes, alpha, phi, N, n, d, vals, batches_per_replica, samples_per_batch=20):
    """g(r), g(-)(r), g(+)(r), <c1.c2>(r) as kickgas's "structure" writes them: per-batch rows of
    150 normalised values on [1, 4)."""
    e = 1.0 - alpha
    edges = 1.0 + 0.02 * np.arange(151)
    r = 0.5 * (edges[:-1] + edges[1:])
    shell = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2) if d == 2 else \
        4.0 / 3.0 * np.pi * (edges[1:] ** 3 - edges[:-1] ** 3)
    ideal = samples_per_batch * 0.5 * N * n * shell
    osc = 0.15 * (1.0 + 0.5 * e) * np.cos(2.0 * np.pi * (r - 1.0) / 1.05) * np.exp(-(r - 1.0) / 0.8)

    def shape(contact):
        return 1.0 + (contact - 1.0) * np.exp(-(r - 1.0) / (0.08 + 0.2 * alpha)) + osc * phi / 0.2

    rows = {k: [] for k in ("g_r", "g_r_minus", "g_r_plus", "c1c2_r")}
    for nb in batches_per_replica:
        g_all, g_m, g_p, cc = [], [], [], []
        for _ in range(nb):
            cm = rng.poisson(0.5 * ideal * shape(vals["Y_minus"]))
            cp = rng.poisson(0.5 * ideal * shape(vals["Y_plus"]))
            g_m.append(2.0 * cm / ideal)
            g_p.append(2.0 * cp / ideal)
            g_all.append((cm + cp) / ideal)
            cnt = np.maximum(cm + cp, 1)
            cc.append(vals["c1c2_contact"] * np.exp(-(r - 1.0) / 1.2) + rng.normal(0.0, 0.5, r.shape) / np.sqrt(cnt))
        for key, data in (("g_r", g_all), ("g_r_minus", g_m), ("g_r_plus", g_p), ("c1c2_r", cc)):
            rows[key].append(np.concatenate(data))
    for key, data in rows.items():
        _write_arrays(rep, key, data)
    notes["g_r"] = "g(r): " + ROWS_NOTE
    notes["g_r_minus"] = "g(r) of approaching pairs, normalised so that g = (g_minus + g_plus)/2: " + ROWS_NOTE
    notes["g_r_plus"] = "g(r) of receding pairs: " + ROWS_NOTE
    notes["c1c2_r"] = "<c1.c2>(r) (eq. a21; NaN for an empty bin): " + ROWS_NOTE


def _snapshot_arrays(rng, rep, notes, alpha, N, L, replicas):
    """The final state of each replica, as kickgas's "snapshot" observable writes it."""
    frames = [_snapshot_frame(rng, alpha, N, L) for _ in range(replicas)]
    for k, name in enumerate(("snapshot_x", "snapshot_y", "snapshot_vx", "snapshot_vy")):
        _write_arrays(rep, name, [f[k] for f in frames])
    _write_arrays(rep, "snapshot_time", [np.array([123.0 + i]) for i in range(replicas)])
    notes["snapshot_x"] = "snapshot_{x,y,z,vx,vy,vz}: one row of N values per replica (final production state)"


def _snapshot_frame(rng, alpha, N, L):
    clustered = max(0.0, 0.7 - alpha) / 0.7
    centres = rng.uniform(0.0, L, size=(6, 2))
    in_cluster = rng.uniform(size=N) < 0.6 * clustered
    which = rng.integers(0, 6, size=N)
    pos = rng.uniform(0.0, L, size=(N, 2))
    pos[in_cluster] = (centres[which[in_cluster]] + rng.normal(0.0, 0.06 * L, size=(in_cluster.sum(), 2))) % L
    vel = rng.normal(0.0, 1.0, size=(N, 2)) * np.where(in_cluster, 0.5, 1.0)[:, None]
    return pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1]


def make_fake_result(path, alphas=(0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0), phis=(0.05, 0.2), N=1000, d=2,
                     K=10.0, replicas=2, batches=8, thermo_only=False, seed=1):
    """g(r) & co. and the snapshots (at the largest phi) in replicas/arrays, as kickgas writes them."""
    rng = np.random.default_rng(seed)
    thermo = ["T", "omega", "T_over_TE", "omega_over_omegaE", "omega_over_omegaE_T", "Z",
              "energy_balance", "a2"]
    with h5py.File(path, "w") as f:
        h = f.create_group("h5md")
        h.attrs["version"] = np.array([1, 1], np.int32)
        h.create_group("author").attrs["name"] = "make_fake_result.py"
        c = h.create_group("creator")
        c.attrs["name"] = "kickgas"
        c.attrs["version"] = "0.1.0-fake"
        par = f.create_group("parameters")
        options = {"alpha": ",".join(f"{a:g}" for a in alphas), "phi": ",".join(f"{p:g}" for p in phis),
                   "N": str(N), "dim": str(d), "kicks-per-collision": f"{K:g}", "seed": str(seed),
                   "production": "200", "equilibration": "50", "batches": str(batches),
                   "replicas": str(replicas), "first-replica": "0", "kick-scheme": "synchronous",
                   "observables": "" if thermo_only else "all", "drive": "auto"}
        for k, v in options.items():
            par.attrs[k] = v
        par.attrs["code_version"] = "0.1.0-fake"
        par.attrs["points"] = np.int64(len(alphas) * len(phis))
        par.attrs["replicas_per_point"] = np.int64(replicas)
        par.attrs["first_replica"] = np.int64(0)
        par.attrs["seed"] = np.uint64(seed)
        pts = f.create_group("points")
        index = 0
        for alpha in alphas:
            for phi in phis:
                g = pts.create_group(f"point_{index:03d}")
                index += 1
                n = float(kt.number_density(phi, d))
                L = (N / n) ** (1.0 / d)
                driven = alpha < 1.0
                omegaE = float(kt.omegaE(1.0, phi, d))
                xi0 = float(kt.Gamma_E(1.0, alpha, phi, d)) if driven else 0.0
                vals = model_values(alpha, phi, d)
                if thermo_only:
                    vals = {k: v for k, v in vals.items() if k in thermo}
                coll_per_replica = int(200 * N)
                attrs = {"alpha": float(alpha), "phi": float(phi), "N": np.int64(N), "dim": np.int64(d),
                         "kicks_per_collision": float(K), "driven": np.int64(driven),
                         "chi_E": float(kt.chi_E(phi, d)), "omega_E": omegaE, "xi0_squared": xi0,
                         "box_length": L, "number_density": n,
                         "injected_power": N * 0.5 * d * xi0 * (1.0 - 1.0 / N),
                         "collisions": np.uint64(coll_per_replica * replicas), "replicas": np.int64(replicas)}
                for k, v in attrs.items():
                    g.attrs[k] = v
                rep = g.create_group("replicas")
                rep.create_dataset("replica", data=np.arange(replicas, dtype=np.int64))
                rep.create_dataset("collisions", data=np.full(replicas, coll_per_replica, np.uint64))
                rep.create_dataset("kicks", data=np.full(replicas, int(coll_per_replica * 2 * K / N), np.uint64))
                rep.create_dataset("simulated_time", data=np.full(replicas, 200.0 * 2 / (vals["omega"])))
                rep.create_dataset("failed", data=np.zeros(replicas, np.int64))
                perf = g.create_group("performance")
                perf.create_dataset("wall_seconds", data=np.full(replicas, coll_per_replica / 4.0e5))
                perf.create_dataset("production_wall_seconds", data=np.full(replicas, coll_per_replica / 4.0e5))
                perf.create_dataset("collisions_per_second", data=np.full(replicas, 4.0e5))
                ser = rep.create_group("series")
                obs = g.create_group("observables")
                for name, mean in vals.items():
                    data = mean + rng.normal(0.0, _noise_scale(name, mean), size=(replicas, batches))
                    if replicas > 1:
                        data[-1, -1] = np.nan           # NaN padding: the last replica has a batch less
                    ser.create_dataset(name, data=data)
                    flat = data[np.isfinite(data)]
                    se = flat.std(ddof=1) / math.sqrt(flat.size) if flat.size > 1 else math.nan
                    ds = obs.create_dataset(name, data=np.array([flat.mean(), se, flat.size], float))
                    if name in ("B_0_0", "chi_minus", "B_1_0", "B_0_1"):
                        ds.attrs["note"] = HEAVY
                if thermo_only:
                    continue
                hg = g.create_group("histograms")
                _distribution_histograms(rng, hg, alpha, d, vals, total=200000)
                notes = {"B_0_0": HEAVY, "chi_minus": HEAVY}
                nb = [batches] * replicas
                if replicas > 1:
                    nb[-1] -= 1
                _pair_arrays(rng, rep, notes, alpha, phi, N, n, d, vals, nb)
                if phi == max(phis):
                    _snapshot_arrays(rng, rep, notes, alpha, N, L, replicas)
                ng = g.create_group("notes")
                for k, v in notes.items():
                    ng.attrs[k] = v
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--alpha", default="0,0.1,0.3,0.5,0.7,0.9,1")
    ap.add_argument("--phi", default="0.05,0.2")
    ap.add_argument("--N", type=int, default=1000)
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--K", type=float, default=10.0)
    ap.add_argument("--replicas", type=int, default=2)
    ap.add_argument("--batches", type=int, default=8)
    ap.add_argument("--thermo-only", action="store_true")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    make_fake_result(a.out, [float(x) for x in a.alpha.split(",")], [float(x) for x in a.phi.split(",")],
                     a.N, a.dim, a.K, a.replicas, a.batches, a.thermo_only, a.seed)
    print(a.out)


if __name__ == "__main__":
    main()
