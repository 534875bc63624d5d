#!/usr/bin/python3
"""Reader for kickgas HDF5 result files (docs/output-format.md; docs/analysis.md summarises it).

    res = read_result("RESULT.h5")
    res["parameters"]["N"]                       # run options, as strings
    p = res["points"][0]                         # one dict per (alpha, phi) point
    p["alpha"], p["phi"], p["N"], p["K"]
    p["observables"]["T_over_TE"]                # {"mean", "stderr", "samples", "note", "description",
                                                 #  "units", "equation", "equation_label"[, "reference",
                                                 #  "reference_basis", ...][, "from_moments", ...][,
                                                 #  "status", "reason", "stderr_meaningful"]}
    p["series"]["T_over_TE"]                     # [R, B] per-replica batch values (NaN-padded)
    p["arrays"]["g_r"]                           # [R, W] per-replica non-estimate rows (NaN-padded)
    p["histograms"]["P_b"]                       # Histogram: edges, counts, density, density_err,
                                                 #  theory_density (per bin, or None), theory_basis
    p["profiles"]["g_r"]                         # Profile: r, value, error (g(r), <c1.c2>(r))
    p["contact"]["log"]["_plus"]                 # Profile in r - sigma near contact (contact_profile)
    p["snapshot"]                                # {"x", "y", "vx", "vy", "time"}: [R, N], or None
    p["notes"]                                   # the point's notes group: {name: text}

Names are those kickgas writes (docs/output-format.md, docs/observables.md). Anything the file
lacks is simply absent from the dicts; nothing here raises for a missing optional group.

Theory comes from the C++ only (include/kickgas/observable_info.hpp): each observable's reference
value and its basis are attributes of observables/NAME, each histogram's theory density per bin
is its theory_density dataset, and smooth curves (over alpha, or densities on a fine grid) come
from `kickgas theory` through theory_curves() below.

Histogram counts become densities by dividing by total * (bin width), with total = sum(counts)
+ underflow + overflow (so the density integrates to the in-range fraction); the error bar of a
bin is sqrt(counts) / (total * width) (Poisson).

Functions of r (g_r, g_r_minus, g_r_plus, c1c2_r) come from replicas/arrays/NAME (per-batch rows
of already normalised values, as kickgas's "structure" observable writes them): the profile is
the mean of all rows of all replicas and its error bar the standard error of that mean; the r
grid is read from the note "rows of B bins, r_k = r0 + dr (k + 1/2)". Snapshots come from
replicas/arrays/snapshot_{x,y,z,vx,vy,vz} (the final state of each replica, one row each).
"""
import functools
import json
import math
import os
import re
import shutil
import subprocess
import warnings

import h5py
import numpy as np

# ---- Observable names kickgas writes, in the order of the report's tables (docs/observables.md)

THERMO = ["T", "omega", "T_over_TE", "omega_over_omegaE", "omega_over_omegaE_T", "Z",
          "energy_balance", "a2"]

COLLISIONAL = ["g2_coll", "G2_coll", "gstar2_coll", "c1sq_coll", "c1c2_coll", "c1starc2star_coll",
               "cos_psi12_coll", "psi12_deg_coll", "b_coll", "sqrt1mb2_coll", "c1c2_over_g_coll",
               "c1c2_over_gcos_coll"]

STRUCTURE = ["Y", "Y_minus", "Y_plus", "chi_minus", "c1c2_contact", "c1c2_dyn", "c1c2_dyn_minus",
             "R0", "R1", "a3", "Gamma"]

B_NAMES = [f"B_{n}_{m}" for n in range(5) for m in range(5)]
SMALL_B_NAMES = [f"b_{n}_{m}" for n in range(5) for m in range(5)]

PROFILE_ARRAYS = ("g_r", "g_r_minus", "g_r_plus", "c1c2_r")   # per-batch rows of a function of r

# The paper's table "recollision" (MD measurements, not theory): R0 (noise-induced) and R1
# (mediated by one third particle) in percent at phi = 0.2, N = 5000 (kicking frequency "much
# higher than the collision frequency").
PAPER_RECOLLISIONS = {  # alpha: (R0 %, R1 %)
    0.0: (52.0, 18.0),
    0.4: (14.0, 15.0),
    0.6: (4.0, 15.0),
    0.95: (0.15, 7.0),
    1.0: (0.0, 6.7),
}

# Attributes of observables/NAME besides the verdict (docs/output-format.md, "Observables").
OBSERVABLE_TEXT_ATTRS = ("description", "units", "equation", "equation_label", "reference_basis", "reference_kind",
                         "reference_temperature", "reference_equation", "reference_equation_label",
                         "from_moments_equation", "from_moments_equation_label")
OBSERVABLE_NUMBER_ATTRS = ("reference", "from_moments", "from_moments_stderr")

POINT_ATTRS = {"alpha": float, "phi": float, "N": int, "dim": int, "kicks_per_collision": float,
               "driven": int, "chi_E": float, "omega_E": float, "xi0_squared": float,
               "box_length": float, "number_density": float, "injected_power": float,
               "collisions": int, "replicas": int}


def _text(value):
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value[()])
    if isinstance(value, np.ndarray):
        return ",".join(_text(v) for v in value.tolist())
    return str(value)


def _scalar(value):
    arr = np.asarray(value)
    if arr.size == 1:
        return arr.reshape(()).item()
    return arr


# ---- Histograms and profiles -------------------------------------------------------------

class Histogram:
    """One merged integer histogram with uniform bins; see the module docstring for densities."""

    def __init__(self, name, counts, edges, underflow=0, overflow=0, attrs=None, theory_density=None,
                 theory_attrs=None):
        self.name = name
        # kickgas's theory density averaged over each bin (histogram_theory_density), or None.
        self.theory_density = None if theory_density is None else np.asarray(theory_density, float)
        self.theory_attrs = {k: _text(v) if isinstance(v, (str, bytes)) else _scalar(v)
                             for k, v in (theory_attrs or {}).items()}
        self.theory_basis = self.theory_attrs.get("basis", "")
        self.counts = np.asarray(counts, dtype=float)
        self.attrs = dict(attrs or {})
        self.edges = np.asarray(edges, dtype=float)
        if self.edges.shape[0] != self.counts.shape[0] + 1:
            raise ValueError(f"histogram {name}: {self.counts.shape[0]} bins but {self.edges.shape[0]} edges")
        self.underflow = float(underflow)
        self.overflow = float(overflow)

    @property
    def centers(self):
        return 0.5 * (self.edges[:-1] + self.edges[1:])

    @property
    def widths(self):
        return np.diff(self.edges)

    @property
    def total(self):
        return float(self.counts.sum() + self.underflow + self.overflow)

    @property
    def density(self):
        t = self.total
        if t <= 0:
            return np.full(self.counts.shape, np.nan)
        return self.counts / (t * self.widths)

    @property
    def density_err(self):
        t = self.total
        if t <= 0:
            return np.full(self.counts.shape, np.nan)
        return np.sqrt(self.counts) / (t * self.widths)

    def moment(self, k):
        """k-th moment of the in-range part, from bin centres (an estimate for plotting)."""
        w = self.counts
        s = w.sum()
        return float((w * self.centers ** k).sum() / s) if s > 0 else math.nan


class Profile:
    """A function of r with error bars: g(r), g(-)(r), g(+)(r), <c1.c2>(r). `method` says how it
    was obtained from the file (shown in the report)."""

    def __init__(self, name, r, value, error=None, method="", edges=None):
        self.name = name
        self.r = np.asarray(r, float)
        self.value = np.asarray(value, float)
        self.error = None if error is None else np.asarray(error, float)
        self.method = method
        self.edges = None if edges is None else np.asarray(edges, float)


def _read_histogram(name, grp):
    attrs = {k: _scalar(v) for k, v in grp.attrs.items()}
    datasets = {k: grp[k][()] for k in grp.keys() if isinstance(grp[k], h5py.Dataset)}
    for key in ("counts", "edges"):
        if key not in datasets:
            raise ValueError(f"histogram {name}: no {key} dataset")
    theory = grp["theory_density"] if "theory_density" in grp else None
    return Histogram(name, datasets["counts"], datasets["edges"], underflow=attrs.get("underflow", 0),
                     overflow=attrs.get("overflow", 0), attrs=attrs,
                     theory_density=None if theory is None else datasets["theory_density"],
                     theory_attrs=None if theory is None else dict(theory.attrs))


def extrapolate_to_contact(profile, contact=1.0, nbins=4, fit_range=0.15):
    """Value at r = contact (sigma) by a weighted straight-line fit to the bins with centres in
    [contact, contact + fit_range] (at least 2, at most nbins bins). Returns (value, error) or
    (nan, nan). The error is the fit's standard error at r = contact."""
    r, y, e = profile.r, profile.value, profile.error
    sel = np.where((r >= contact) & (r <= contact + fit_range) & np.isfinite(y))[0][:nbins]
    if sel.size < 2:
        sel = np.where((r >= contact) & np.isfinite(y))[0][:2]
    if sel.size < 2:
        return math.nan, math.nan
    x = r[sel] - contact
    yy = y[sel]
    if e is not None and np.all(np.isfinite(e[sel])) and np.all(e[sel] > 0):
        w = 1.0 / e[sel] ** 2
    else:
        w = np.ones_like(yy)
    A = np.vstack([np.ones_like(x), x]).T
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    coef = cov @ (A.T @ (w * yy))
    return float(coef[0]), float(math.sqrt(max(cov[0, 0], 0.0)))


_ROWS_NOTE = re.compile(r"rows of (\d+) bins, r_k = ([-+0-9.eE]+) \+ ([-+0-9.eE]+) \(k \+ 1/2\)")


def _rows(p, key):
    """All rows of a per-replica array, NaN padding and absent replicas (length -1) dropped."""
    arr = p["arrays"][key]
    lengths = p["array_lengths"].get(key)
    out = []
    for r in range(arr.shape[0]):
        n = int(lengths[r]) if lengths is not None else int(np.count_nonzero(~np.isnan(arr[r])))
        if n > 0:
            out.append(arr[r, :n])
    return out


def array_profile(p, key):
    """Profile from per-batch rows of bins (replicas/arrays/NAME, see the module docstring)."""
    m = _ROWS_NOTE.search(p["notes"].get(key, ""))
    if not m:
        return None
    bins, r0, dr = int(m.group(1)), float(m.group(2)), float(m.group(3))
    rows = [x for x in _rows(p, key) if x.size % bins == 0]
    if not rows:
        return None
    data = np.concatenate([x.reshape(-1, bins) for x in rows])
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # all-NaN bins (empty at every sample)
        value = np.nanmean(data, axis=0)
        count = np.count_nonzero(np.isfinite(data), axis=0)
        err = np.nanstd(data, axis=0, ddof=1) / np.sqrt(np.maximum(count, 1))
    err[count < 2] = np.nan
    edges = r0 + dr * np.arange(bins + 1)
    return Profile(key, 0.5 * (edges[:-1] + edges[1:]), value, err,
                   f"mean of the per-batch rows of all replicas ({data.shape[0]} rows)", edges)


# Near-contact grids of the structure observable in delta = r - sigma (docs/observables.md,
# "Contact"): g_contact_log* rows of 31 values (delta < 1e-7 with the round-off overlaps, then
# log10(delta) uniform on [-7, -1), 5 per decade), g_contact_fine* rows of 50 bins of 0.002.
CONTACT_EDGES = {"log": np.concatenate([[0.0], 10.0 ** np.linspace(-7.0, -1.0, 31)]),
                 "fine": 0.002 * np.arange(51)}


def contact_profile(p, grid, side=""):
    """g, g(-) or g(+) (side "", "_minus", "_plus") near contact on the "log" or "fine" grid: a
    Profile whose r is delta = r - sigma (geometric bin centres on the log grid; the first log bin,
    [0, 1e-7), is placed at 10^-7.1). The value is the mean of the per-batch rows weighted by the
    batches' static samples (the pooled g), the error the standard error of the rows; None if the
    file has no such rows."""
    key = ("g_contact_log" if grid == "log" else "g_contact_fine") + side
    if key not in p["arrays"]:
        return None
    edges = CONTACT_EDGES[grid]
    bins = edges.size - 1
    rows = [x for x in _rows(p, key) if x.size % bins == 0]
    if not rows:
        return None
    data = np.concatenate([x.reshape(-1, bins) for x in rows])
    weights = np.ones(data.shape[0])
    if "static_samples" in p["series"]:
        s = p["series"]["static_samples"]
        s = s[np.isfinite(s)]
        if s.size == data.shape[0]:
            weights = s
    value = (data * weights[:, None]).sum(0) / weights.sum()
    err = data.std(0, ddof=1) / math.sqrt(data.shape[0]) if data.shape[0] > 1 else None
    if grid == "log":
        r = np.sqrt(edges[:-1] * edges[1:])
        r[0] = 10.0 ** -7.1
    else:
        r = 0.5 * (edges[:-1] + edges[1:])
    return Profile(key, r, value, err, f"per-batch rows weighted by static samples ({data.shape[0]} rows)", edges)


def snapshot_from_arrays(p):
    """{x, y[, z], vx, vy[, vz], time}: one frame per replica, or None."""
    names = {"x": "snapshot_x", "y": "snapshot_y", "z": "snapshot_z",
             "vx": "snapshot_vx", "vy": "snapshot_vy", "vz": "snapshot_vz"}
    if not all(names[k] in p["arrays"] for k in ("x", "y")):
        return None
    rows = {k: _rows(p, v) for k, v in names.items() if v in p["arrays"]}
    n = min(len(r) for r in rows.values())
    if n == 0:
        return None
    snap = {k: np.array(r[:n]) for k, r in rows.items()}
    if "snapshot_time" in p["arrays"]:
        snap["time"] = np.array([t[0] for t in _rows(p, "snapshot_time")[:n]])
    return snap


# ---- Points and files ------------------------------------------------------------------

def read_point(grp, name=None):
    """One (alpha, phi) point group as a dict (see the module docstring)."""
    p = {"name": name or grp.name.split("/")[-1], "attrs": {}}
    for key, value in grp.attrs.items():
        p["attrs"][key] = _scalar(value)
    for key, conv in POINT_ATTRS.items():
        if key in p["attrs"]:
            try:
                p[key] = conv(p["attrs"][key])
            except (TypeError, ValueError):
                p[key] = p["attrs"][key]
    p["K"] = p.get("kicks_per_collision")
    p["replica_table"] = {}
    p["series"] = {}
    p["arrays"] = {}
    p["array_lengths"] = {}
    p["notes"] = {}
    if "replicas" in grp and isinstance(grp["replicas"], h5py.Group):
        rg = grp["replicas"]
        for key in rg.keys():
            if isinstance(rg[key], h5py.Dataset):
                p["replica_table"][key] = np.asarray(rg[key][()])
        if "series" in rg:
            for key in rg["series"].keys():
                p["series"][key] = np.atleast_2d(np.asarray(rg["series"][key][()], float))
        if "arrays" in rg:
            for key in rg["arrays"].keys():
                arr = np.asarray(rg["arrays"][key][()], float)
                p["arrays"][key] = arr.reshape(arr.shape[0], -1) if arr.ndim >= 1 and arr.size else arr
                if "array_lengths" in rg and key in rg["array_lengths"]:
                    p["array_lengths"][key] = np.asarray(rg["array_lengths"][key][()], np.int64)
    # What the replicas cost on the machine that ran them (docs/output-format.md, performance).
    p["performance"] = {key: np.asarray(ds[()]) for key, ds in grp["performance"].items()} \
        if "performance" in grp else {}
    if "notes" in grp and isinstance(grp["notes"], h5py.Group):
        p["notes"] = {k: _text(v) for k, v in grp["notes"].attrs.items()}
    p["observables"] = {}
    if "observables" in grp:
        for key in grp["observables"].keys():
            ds = grp["observables"][key]
            v = np.asarray(ds[()], float).ravel()
            entry = {"mean": float(v[0]) if v.size > 0 else math.nan,
                     "stderr": float(v[1]) if v.size > 1 else math.nan,
                     "samples": float(v[2]) if v.size > 2 else math.nan,
                     "note": _text(ds.attrs["note"]) if "note" in ds.attrs else "",
                     "status": _text(ds.attrs["status"]) if "status" in ds.attrs else ""}
            for attr in OBSERVABLE_TEXT_ATTRS:
                if attr in ds.attrs:
                    entry[attr] = _text(ds.attrs[attr])
            for attr in OBSERVABLE_NUMBER_ATTRS:
                if attr in ds.attrs:
                    entry[attr] = float(_scalar(ds.attrs[attr]))
            if "status" in ds.attrs:  # the point's verdict on this statistic (docs/observables.md)
                entry["reason"] = _text(ds.attrs.get("reason", ""))
                entry["stderr_meaningful"] = bool(_scalar(ds.attrs.get("stderr_meaningful", 1)))
            p["observables"][key] = entry
    p["histograms"] = {}
    p["profiles"] = {}
    p["problems"] = []
    if "histograms" in grp:
        for key in grp["histograms"].keys():
            try:
                p["histograms"][key] = _read_histogram(key, grp["histograms"][key])
            except (ValueError, KeyError) as exc:
                p["problems"].append(f"histogram {key}: {exc}")
    for key in p["arrays"]:
        if key in PROFILE_ARRAYS:
            prof = array_profile(p, key)
            if prof is not None:
                p["profiles"][key] = prof
            else:
                p["problems"].append(f"arrays/{key}: no note \"rows of B bins, ...\" or rows not of B bins")
    p["contact"] = {grid: {side: prof for side in ("", "_minus", "_plus")
                           if (prof := contact_profile(p, grid, side)) is not None} for grid in ("log", "fine")}
    p["snapshot"] = snapshot_from_arrays(p)
    return p


def read_result_or_exit(parser, path):
    """read_result for a command-line script: an unreadable or foreign file is a usage error
    (parser.error: the message and exit status 2), not a traceback."""
    if not os.path.isfile(path):
        parser.error(f"{path}: no such file")
    try:
        return read_result(path)
    except (OSError, KeyError, ValueError) as err:
        parser.error(f"{path}: not a readable kickgas result file ({err})")


def read_result(path):
    """The whole file: {"path", "h5md": {...}, "parameters": {...}, "points": [dict, ...]}."""
    out = {"path": str(path), "h5md": {}, "parameters": {}, "points": []}
    with h5py.File(path, "r") as f:
        if "h5md" in f:
            g = f["h5md"]
            out["h5md"]["version"] = [int(v) for v in np.atleast_1d(g.attrs.get("version", []))]
            for sub in ("author", "creator"):
                if sub in g:
                    out["h5md"][sub] = {k: _text(v) for k, v in g[sub].attrs.items()}
        if "parameters" in f:
            out["parameters"] = {k: _text(v) for k, v in f["parameters"].attrs.items()}
        if "points" in f:
            names = sorted(f["points"].keys())
            for name in names:
                if isinstance(f["points"][name], h5py.Group):
                    out["points"].append(read_point(f["points"][name], name))
    out["points"].sort(key=lambda p: (p.get("phi", 0.0), p.get("alpha", 0.0), p["name"]))
    return out


def observable(point, name):
    """(mean, stderr) of an observable, or None."""
    o = point["observables"].get(name)
    if o is None or not np.isfinite(o["mean"]):
        return None
    return o["mean"], o["stderr"]


def has_any(points, names):
    return any(observable(p, n) is not None for p in points for n in names)


def scan_groups(points):
    """Points grouped into alpha scans: {(phi, N, K, dim): [points sorted by alpha]}."""
    groups = {}
    for p in points:
        key = (p.get("phi"), p.get("N"), p.get("K"), p.get("dim", 2))
        groups.setdefault(key, []).append(p)
    for key in groups:
        groups[key].sort(key=lambda p: p.get("alpha", 0.0))
    return dict(sorted(groups.items(), key=lambda kv: tuple(-1 if v is None else v for v in kv[0])))


def point_label(p):
    """'alpha=A, phi=P, K=K' (K omitted when the point does not record it): results of different K
    are different experiments, so every label of a point states it."""
    parts = [f"alpha={p.get('alpha'):g}", f"phi={p.get('phi'):g}"]
    if p.get("K") is not None:
        parts.append(f"K={p['K']:g}")
    return ", ".join(parts)


def group_label(key, show_N=True, show_K=True):
    phi, N, K, d = key
    parts = [f"phi={phi:g}"]
    if show_N and N is not None:
        parts.append(f"N={N}")
    if show_K and K is not None:
        parts.append(f"K={K:g}")
    return ", ".join(parts)


# ---- Theory curves from the C++ (`kickgas theory`, docs/theory.md) -------------------------------

class KickgasNotFound(RuntimeError):
    """No kickgas binary to ask for theory curves."""


class TheoryCommandFailed(RuntimeError):
    """`kickgas theory` exited with an error (e.g. a binary older than the command)."""


def kickgas_binary():
    """The kickgas binary: $KICKGAS_BINARY, else build/kickgas of this repository, else kickgas on
    PATH (as jobs/*.sh find it). Raises KickgasNotFound with what was tried."""
    tried = []
    env = os.environ.get("KICKGAS_BINARY")
    if env:
        if os.path.isfile(env) and os.access(env, os.X_OK):
            return env
        tried.append(f"KICKGAS_BINARY={env} (not an executable)")
    repo_build = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "kickgas")
    if os.path.isfile(repo_build) and os.access(repo_build, os.X_OK):
        return os.path.normpath(repo_build)
    tried.append(os.path.normpath(repo_build))
    on_path = shutil.which("kickgas")
    if on_path:
        return on_path
    tried.append("kickgas on PATH")
    raise KickgasNotFound("the theory curves come from `kickgas theory`, but no kickgas binary was found (tried: "
                          + "; ".join(tried) + "); build it (scripts/build.sh) or set KICKGAS_BINARY")


@functools.lru_cache(maxsize=64)
def _theory_json(args):
    cmd = [kickgas_binary(), "theory"] + list(args)
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        raise TheoryCommandFailed(f"kickgas theory failed: {cmd[0]} theory ... exited with status {run.returncode}"
                                  + (f": {run.stderr.strip()[-500:]}" if run.stderr.strip() else ""))
    return json.loads(run.stdout)


def theory_curves(dim, phi, alphas=None, curves=("references", "distributions"), points=None, bins=None,
                  measured=None, injection_factor=None):
    """The JSON of `kickgas theory` (docs/theory.md) as a dict: "alpha", "constants",
    "references" {NAME: {"value": [per alpha], "basis", ...}}, "distributions" {HIST: {"x",
    "maxwellian"[, "sonine": [per alpha]]}}[, "from_moments"]. alphas None: kickgas's grid 0, 0.005,
    ..., 1. measured: {NAME: (mean, stderr)} of one point (one alpha), for the references at the
    measured T and "from_moments". Cached per argument list; raises KickgasNotFound without a
    binary and TheoryCommandFailed when the command fails."""
    args = ["--dimension", str(int(dim)), "--phi", repr(float(phi)), "--curves", ",".join(curves)]
    if alphas is not None:
        args += ["--alpha", ",".join(repr(float(a)) for a in alphas)]
    if points is not None:
        args += ["--points", str(int(points))]
    if bins is not None:
        args += ["--bins", str(int(bins))]
    if injection_factor is not None:
        args += ["--injection-factor", repr(float(injection_factor))]
    if measured:
        items = [f"{k}={float(m)!r}" + (f":{float(e)!r}" if math.isfinite(e) else "")
                 for k, (m, e) in sorted(measured.items()) if math.isfinite(m)]
        args += ["--measured", ",".join(items)]
    return _theory_json(tuple(args))


def theory_reference_curve(dim, phi, name):
    """(alpha grid, reference values with NaN where there is none) of one statistic."""
    t = theory_curves(dim, phi, curves=("references",))
    ref = t["references"].get(name)
    a = np.array(t["alpha"], float)
    if ref is None:
        return a, np.full(a.shape, np.nan)
    return a, np.array([np.nan if v is None else v for v in ref["value"]], float)


def reference(point, name):
    """The file's theory reference of an observable (attribute `reference`), or None."""
    o = point["observables"].get(name)
    if o is None or "reference" not in o or not np.isfinite(o["reference"]):
        return None
    return o["reference"]


def require_theory_or_exit(parser):
    """For a command-line script that draws theory curves: a missing or unusable kickgas binary is a
    usage error (parser.error: the message and exit status 2), not a traceback."""
    try:
        theory_curves(2, 0.1, alphas=(0.5,), curves=("references",))
    except (KickgasNotFound, TheoryCommandFailed) as err:
        parser.error(str(err))
