#!/usr/bin/python3
"""Writes a synthetic kickgas result file (the HDF5 layout of docs/output-format.md) for testing
the analysis without a simulation.

    make_fake_result.py OUT.h5 [--alpha 0.1,0.3,...] [--phi 0.05,0.2] [--N 1000] [--replicas 2]
                        [--batches 8] [--thermo-only] [--seed 1]

The values are NOT physics: they are smooth functions of alpha shaped after the paper's figures
(T/T_E somewhat above 1, omega/omega_E rising steeply towards 5.6, B_00 diverging, grazing
collisions at small alpha, ...) around kickgas's kinetic-theory values (`kickgas theory`, so the
binary must be found: KICKGAS_BINARY or build/kickgas), with Gaussian batch noise. Histograms are
multinomial samples of such distorted distributions. The theory attributes of observables/NAME and
the histograms' theory_density datasets are those kickgas writes, from `kickgas theory` at each point
(with --measured for the references at the measured T and the predictions from the moments).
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
import kickgas_results as kr  # noqa: E402

# Every fake histogram has this many bins on the range kickgas bins it on (kickgas theory --bins).
FAKE_BINS = 60


HEAVY = "heavy tail: <1/|g.n|>_coll has infinite variance even under molecular chaos (synthetic note)"


def _interp_recollisions(alpha, column):
    a = np.array(sorted(kr.PAPER_RECOLLISIONS))
    v = np.array([kr.PAPER_RECOLLISIONS[x][column] for x in a]) / 100.0
    return float(np.interp(alpha, a, v))


class Theory:
    """kickgas's theory at the fake's alphas of one (phi, d): references and histogram densities."""

    def __init__(self, alphas, phi, d):
        self.alphas, self.phi, self.d = sorted(alphas), phi, d
        self.refs = kr.theory_curves(d, phi, alphas=self.alphas, curves=("references", "info"))
        self.fine = kr.theory_curves(d, phi, alphas=self.alphas, curves=("distributions",), points=1200)
        self.binned = kr.theory_curves(d, phi, alphas=self.alphas, curves=("distributions",), bins=FAKE_BINS)
        self.constants = self.refs["constants"]

    def ref(self, name, alpha):
        return self.refs["references"][name]["value"][self.alphas.index(alpha)]

    def _curve(self, table, hist, alpha, sonine):
        dist = table["distributions"][hist]
        return np.asarray(dist["sonine"][self.alphas.index(alpha)] if sonine else dist["maxwellian"], float)

    def density(self, hist, alpha, sonine=False):
        """The theory density as a function (interpolated on kickgas's fine grid, 0 outside)."""
        x = np.asarray(self.fine["distributions"][hist]["x"], float)
        y = self._curve(self.fine, hist, alpha, sonine)
        return lambda t: np.interp(t, x, y, left=0.0, right=0.0)

    def binned_density(self, hist, alpha, sonine):
        dist = self.binned["distributions"][hist]
        return np.asarray(dist["edges"], float), self._curve(self.binned, hist, alpha, sonine), dist


def model_values(alpha, phi, d, th):
    """Synthetic 'true' means of every observable at (alpha, phi); th: Theory of (phi, d)."""
    e = 1.0 - alpha
    chiE = float(th.constants["chi_E"])
    a2t = float(th.ref("a2", alpha))
    T = 1.0 + 0.4 * e ** 1.5
    w = math.sqrt(T) * (1.0 + 4.0 * e ** 4)
    v = {}
    driven = alpha < 1.0
    v["T"] = T
    v["omega"] = w * float(th.constants["omega_E"])
    if driven:
        v["T_over_TE"] = T
        v["omega_over_omegaE"] = w
        v["energy_balance"] = 1.0
    v["omega_over_omegaE_T"] = w / math.sqrt(T)
    v["Z"] = float(th.ref("Z", alpha)) * (1.0 + 0.03 * e)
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
    v["g2_coll"] = th.ref("g2_coll", alpha) - 2.2 * e ** 2
    v["G2_coll"] = th.ref("G2_coll", alpha)
    v["gstar2_coll"] = v["g2_coll"] - (1.0 - alpha ** 2) * 2.0 * (1.0 - 0.5 * e)
    v["c1sq_coll"] = th.ref("c1sq_coll", alpha) - 0.55 * e ** 2
    v["c1c2_coll"] = th.ref("c1c2_coll", alpha) + 0.55 * e ** 2
    v["c1starc2star_coll"] = th.ref("c1starc2star_coll", alpha) + 0.3 * e ** 2
    v["cos_psi12_coll"] = th.ref("cos_psi12_coll", alpha) + 0.73 * e ** 2
    v["psi12_deg_coll"] = th.ref("psi12_deg_coll", alpha) - 47.0 * e ** 2
    v["b_coll"] = th.ref("b_coll", alpha) + 0.25 * e ** 3
    v["sqrt1mb2_coll"] = th.ref("sqrt1mb2_coll", alpha) - 0.2 * e ** 3
    v["c1c2_over_g_coll"] = 0.05 * e ** 2
    v["c1c2_over_gcos_coll"] = 0.2 * e ** 2
    Y = chiE * (1.0 + 20.0 * e ** 4)
    ratio = alpha + 0.3 * e ** 2 if driven else 1.0      # Y(-)/Y(+), above alpha
    Yp = 2.0 * Y / (1.0 + ratio)
    v["Y"], v["Y_plus"], v["Y_minus"] = Y, Yp, ratio * Yp
    v["chi_minus"] = chiE * B[(0, 0)]
    v["c1c2_contact"] = 0.3 * e ** 2
    v["c1c2_dyn_minus"] = th.ref("c1c2_dyn_minus", alpha) - 0.1 * e ** 2
    v["c1c2_dyn"] = th.ref("c1c2_dyn", alpha) + 0.05 * e ** 2
    v["R0"] = _interp_recollisions(alpha, 0)
    v["R1"] = _interp_recollisions(alpha, 1)
    v["a3"] = -0.01 * e
    if driven:
        v["Gamma"] = th.ref("Gamma", alpha)    # m xi0^2 (injection factor 1)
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


def _bin_average(density, edges, points_per_bin=16):
    """Midpoint-rule average of a density over each bin (the fake's sampling probabilities)."""
    u = (np.arange(points_per_bin) + 0.5) / points_per_bin
    pts = edges[:-1, None] + np.diff(edges)[:, None] * u[None, :]
    return density(pts.ravel()).reshape(pts.shape).mean(axis=1)


def _distribution_histograms(rng, grp, alpha, d, vals, total, th):
    """The collisional and speed histograms on kickgas's ranges, with kickgas's theory_density."""
    e = 1.0 - alpha

    def put(name, density, sonine):
        edges, theory, dist = th.binned_density(name, alpha, sonine)
        probs = np.clip(_bin_average(density, edges), 0.0, None) * np.diff(edges)
        counts, outside = _multinomial(rng, probs, total)
        _write_histogram(grp, name, edges, counts, overflow=outside)
        t = grp[name].create_dataset("theory_density", data=theory)
        if sonine:
            t.attrs["a2"] = float(th.ref("a2", alpha))
        for key in ("basis", "equation_label", "equation"):
            t.attrs[key] = dist[key]
        info = th.refs["info"][name]
        for key in ("description", "units", "equation_label", "equation"):
            grp[name].attrs[key] = info[key]

    s_g = math.sqrt(max(vals["g2_coll"], 0.3) / th.ref("g2_coll", alpha))
    p_g = th.density("P_g", alpha, sonine=True)
    put("P_g", lambda g: p_g(g / s_g) / s_g, True)
    put("P_G", th.density("P_G", alpha, sonine=True), True)
    s_v = math.sqrt(max(vals["c1sq_coll"], 0.3) / float(th.constants["c1sq_coll_maxwellian"]))
    p_v = th.density("P_v", alpha)
    put("P_v", lambda v: p_v(v / s_v) / s_v, False)
    p = min(0.5 * e ** 2, 0.9)
    p_b = th.density("P_b", alpha)
    put("P_b", lambda b: (1.0 - p) * p_b(b) + p * 30.0 * np.clip(b, 0, 1) ** 29, False)
    q = min(0.5 * e ** 2, 0.9)
    p_cos = th.density("P_cos_psi12", alpha)
    put("P_cos_psi12", lambda x: (1.0 - q) * p_cos(x) + q * 8.0 * ((1.0 + np.clip(x, -1, 1)) / 2.0) ** 15, False)
    s_y = max(1.0 - 0.6 * e, 0.2)
    p_y = th.density("P_c1c2", alpha)
    put("P_c1c2", lambda y: p_y((y - 0.2 * e ** 2) / s_y) / s_y, False)
    put("f_c", th.density("f_c", alpha, sonine=True), True)


def _theory_attributes(ds, name, info, point_theory):
    """The attributes kickgas writes on observables/NAME (docs/output-format.md), from `kickgas
    theory` at the point (point_theory: its JSON with --measured)."""
    entry = info.get(name)
    for key in ("description", "units", "equation_label", "equation"):
        ds.attrs[key] = entry[key] if entry else ""
    ref = point_theory["references"].get(name)
    if ref is not None and ref["value"][0] is not None:
        ds.attrs["reference"] = float(ref["value"][0])
        ds.attrs["reference_basis"] = ref["basis"]
        ds.attrs["reference_kind"] = ref["kind"]
        ds.attrs["reference_temperature"] = ref["temperature"]
        ds.attrs["reference_equation_label"] = ref["equation_label"]
        ds.attrs["reference_equation"] = ref["equation"]
    pred = point_theory.get("from_moments", {}).get(name)
    if pred is not None:
        ds.attrs["from_moments"] = float(pred["value"])
        ds.attrs["from_moments_stderr"] = float(pred["stderr"])
        ds.attrs["from_moments_equation_label"] = pred["equation_label"]
        ds.attrs["from_moments_equation"] = pred["equation"]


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
        theories = {phi: Theory(alphas, phi, d) for phi in phis}
        for alpha in alphas:
            for phi in phis:
                th = theories[phi]
                g = pts.create_group(f"point_{index:03d}")
                index += 1
                n = float(th.constants["number_density"])
                L = (N / n) ** (1.0 / d)
                driven = alpha < 1.0
                omegaE = float(th.constants["omega_E"])
                xi0 = float(th.ref("Gamma", alpha)) if driven else 0.0
                vals = model_values(alpha, phi, d, th)
                if thermo_only:
                    vals = {k: v for k, v in vals.items() if k in thermo}
                coll_per_replica = int(200 * N)
                attrs = {"alpha": float(alpha), "phi": float(phi), "N": np.int64(N), "dim": np.int64(d),
                         "kicks_per_collision": float(K), "driven": np.int64(driven),
                         "chi_E": float(th.constants["chi_E"]), "omega_E": omegaE, "xi0_squared": xi0,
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
                estimates = {}
                for name, mean in vals.items():
                    data = mean + rng.normal(0.0, _noise_scale(name, mean), size=(replicas, batches))
                    if replicas > 1:
                        data[-1, -1] = np.nan           # NaN padding: the last replica has a batch less
                    ser.create_dataset(name, data=data)
                    flat = data[np.isfinite(data)]
                    se = flat.std(ddof=1) / math.sqrt(flat.size) if flat.size > 1 else math.nan
                    ds = obs.create_dataset(name, data=np.array([flat.mean(), se, flat.size], float))
                    estimates[name] = (flat.mean(), se)
                    if name in ("B_0_0", "chi_minus", "B_1_0", "B_0_1"):
                        ds.attrs["note"] = HEAVY
                # The reference attributes at this point: `kickgas theory` with the measured means.
                at_point = kr.theory_curves(d, phi, alphas=[alpha], curves=("references",),
                                            measured=estimates, injection_factor=1.0 - 1.0 / N)
                for name in vals:
                    _theory_attributes(obs[name], name, th.refs["info"], at_point)
                if thermo_only:
                    continue
                hg = g.create_group("histograms")
                _distribution_histograms(rng, hg, alpha, d, vals, 200000, th)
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
