#!/usr/bin/python3
"""The speed-accuracy study (issue 13): how K (kicks per Enskog mean free time), N and the other
run knobs move the measured statistics, what each costs, and the cheapest settings whose bias
stays below a stated relative precision. Reads the result files of jobs/speed_accuracy.sh and
writes docs/speed-vs-accuracy.md with its figures.

    analysis/speed_accuracy.py RESULT.h5 ... [--doc docs/speed-vs-accuracy.md]

Each (result file, point) is one run: its knobs (alpha, phi, dim, N, K, kick scheme, mean kick,
guard, guard angle, sample interval, production, replicas), its estimates (mean, standard error)
and its cost in core-seconds: the row's user + system CPU time (RESULT.h5.cpu, written by the
driver; shared among a row's points in proportion to their performance/wall_seconds), else the
summed performance/wall_seconds.
Runs with identical knobs are pooled (inverse-variance weights, costs added). Series are found
from the knobs, not from table names: a K series is every run that differs only in K (at
production and replicas, the most precise run per K), an N series only in N (production and
replicas free), a knob comparison only in one of the kick scheme, the mean kick, the guard, its
angle and the sample interval, and a length series only in production and replicas.

Fits (weighted least squares, weights 1/SE^2, parameter errors from the covariance of the
linearised fit, not rescaled by chi^2/dof, which is reported):
  K:  X(K) = X_inf + a K^-p over K >= 3 (3 parameters; p on a grid, then Gauss-Newton errors);
      and X(K) = X_inf + b/K over K >= 30 as a check of the form.
  N:  X(N) = X_inf + c/N over all N.
The K verdict of an observable at a point, in this order:
  flat:     a constant fits every K >= K0 (chi^2 p-value >= 0.01) for the smallest measured K0
            with at least 3 K values above it, and the constant does not move beyond 1 % or
            3 SE when K0's point is dropped;
  steep:    the last step (second-largest K to the largest) moves X by more than 1 % of X and
            more than 3 combined SE, in the direction of the step before it: the largest K is
            still on a steep slope, and X_inf is an extrapolation beyond the data;
  scatter:  neither a constant nor the power law fits, and the steps between successive K
            (K >= 3) change sign at least twice: the values scatter beyond their error bars
            (which then underestimate the error, e.g. slow cluster fluctuations) and no K trend
            is resolved;
  no limit: the power law fails (p-value < 0.001), or p < 0.1, or p's error exceeds p;
  limit:    otherwise; "(forms disagree)" when the power law's X_inf and that of X_inf + b/K
            differ by more than 3 combined SE (the limit then depends on the assumed form).
The K that meets a precision eps is the smallest K with |a| K^-p <= eps |X_inf| (power law), or
for a flat observable the smallest measured K from which every value is within eps of the
constant (or within 3 SE of it); it is not given when X_inf's own error, or for a flat
observable the median SE from K0 on, exceeds eps |X_inf| ("precision not resolved"), or when
there is no limit.
"""
import argparse
import math
import os
import sys
from collections import defaultdict

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from kickgas_results import read_result  # noqa: E402

# (name in the file, label, fallback name). B_0_0 twice: the plain 1/g_n average (B_0_0; not fitted
# where its verdict says its error bar is not meaningful) and its value at the cutoff 0.1 v_E
# (B_0_0_cut0p1, docs/observables.md "Heavy tails"). Files written before the cutoff scan existed
# name them B_0_0_raw and B_0_0; read_runs renames those.
OBSERVABLES = [
    ("T_over_TE", "T/T_E", None),
    ("omega_over_omegaE", "ω/ω_E", None),
    ("a2", "a2", None),
    ("b_coll", "⟨b⟩", None),
    ("cos_psi12_coll", "⟨cos ψ12⟩", None),
    ("c1sq_coll", "⟨c1²⟩_coll", None),
    ("B_0_0", "B_0_0 (plain 1/g_n)", None),
    ("B_0_0_cut0p1", "B_0_0 (cutoff 0.1 v_E)", None),
    ("Y", "Y", None),
    ("R0", "R0", None),
    ("R1", "R1", None),
    ("p_over_pE", "p/p_E", None),
    ("energy_balance", "energy balance", None),
]
# Y is a contact value that diverges as alpha -> 0: no limits are fitted to it below this alpha.
Y_ALPHA_MIN = 0.5
PRECISIONS = [0.01, 0.001]
KNOB_DEFAULTS = {"scheme": "synchronous", "keep_mean": False, "guard": "rotation-no-recollision",
                 "angle": 2.5, "sample_interval": 1.0}
FIT_K_MIN = 3
FIT_INV_K_MIN = 30


# ---- Reading ---------------------------------------------------------------------------------

class Run:
    """One (result file, point), or several pooled runs with identical knobs."""

    def __init__(self, knobs, values, cost, collisions, files, notes=None):
        self.notes = notes or {}    # name -> the file's note on that observable
        self.knobs = knobs          # dict
        self.values = values        # name -> (mean, se)
        self.cost = cost            # core-seconds
        self.collisions = collisions
        self.files = files

    def key(self, drop=()):
        return tuple((k, v) for k, v in sorted(self.knobs.items()) if k not in drop)

    def get(self, name):
        return self.values.get(name, (math.nan, math.nan))


def read_cpu(path):
    """User + system CPU seconds from jobs/speed_accuracy.sh's RESULT.h5.cpu, else None."""
    try:
        with open(path) as f:
            return sum(float(x) for x in f.read().split())
    except (OSError, ValueError):
        return None


def observable_name(run_values, name, fallback):
    if name in run_values:
        return name
    return fallback if fallback in run_values else name


def read_runs(paths):
    runs = []
    for path in paths:
        res = read_result(path)
        par = res["parameters"]
        # The rotation guards act for alpha <= guard-max-alpha (files before it: alpha < guard-below-alpha).
        if "guard-max-alpha" in par:
            guard_acts = lambda a, lim=float(par["guard-max-alpha"]): a <= lim
        else:
            guard_acts = lambda a, lim=float(par.get("guard-below-alpha", "0.5")): a < lim
        walls = [float(np.sum(p.get("performance", {}).get("wall_seconds", [np.nan])))
                 for p in res["points"]]
        cpu = read_cpu(path + ".cpu")
        for p, wall in zip(res["points"], walls):
            alpha = float(p["alpha"])
            guard = par.get("collapse-guard", "none")
            angle = float(par.get("rotation-max-angle", "2.5"))
            if guard.startswith("rotation") and not guard_acts(alpha):
                guard, angle = "inactive", 0.0   # the guard does not act at this alpha
            knobs = {
                "alpha": alpha, "phi": float(p["phi"]), "dim": int(p["dim"]), "N": int(p["N"]),
                "K": float(p["K"]), "scheme": par.get("kick-scheme", "synchronous"),
                "keep_mean": par.get("keep-mean-kick", "false") == "true", "guard": guard,
                "angle": angle, "sample_interval": float(par.get("sample-interval", "1")),
                "production": float(par.get("production", "nan")), "replicas": int(p["replicas"]),
            }
            values = {}
            obs = dict(p["observables"])
            if "B_0_0_raw" in obs:  # an older file: B_0_0 was the regularised value, B_0_0_raw the plain one
                obs["B_0_0_cut0p1"] = obs.pop("B_0_0")
                obs["B_0_0"] = dict(obs.pop("B_0_0_raw"), stderr_meaningful=False)
            # A verdict that calls the error bar not meaningful counts as "unreliable" (not fitted).
            notes = {name: o.get("note", "") + ("; error bar unreliable: " + o.get("status", "")
                                                 if o.get("stderr_meaningful", True) is False else "")
                     for name, o in obs.items()}
            for name, o in obs.items():
                m, s = o.get("mean"), o.get("stderr")
                if m is not None and s is not None and np.isfinite(m) and np.isfinite(s):
                    values[name] = (float(m), float(s))
            table = p.get("replica_table", {})
            # CPU seconds of the row, shared among its points in proportion to their wall time
            cost = cpu * wall / sum(walls) if cpu is not None else wall
            coll = float(np.sum(table.get("collisions", [p.get("collisions", 0)])))
            runs.append(Run(knobs, values, cost, coll, [os.path.basename(path)], notes))
    return pool(runs)


def pool(runs):
    groups = defaultdict(list)
    for r in runs:
        groups[r.key()].append(r)
    out = []
    for group in groups.values():
        if len(group) == 1:
            out.append(group[0])
            continue
        values = {}
        for name in set.intersection(*(set(r.values) for r in group)):
            ms = np.array([r.values[name][0] for r in group])
            ss = np.array([r.values[name][1] for r in group])
            if np.all(ss > 0):
                w = 1 / ss ** 2
                values[name] = (float(np.sum(w * ms) / np.sum(w)), float(1 / math.sqrt(np.sum(w))))
            else:
                values[name] = (float(np.mean(ms)), 0.0)
        knobs = dict(group[0].knobs)
        knobs["replicas"] = group[0].knobs["replicas"]   # the key keeps the per-run count
        out.append(Run(knobs, values, sum(r.cost for r in group),
                       sum(r.collisions for r in group), sum((r.files for r in group), []),
                       group[0].notes))
    return out


# ---- Fits ------------------------------------------------------------------------------------

def chi2_sf(chi2, dof):
    """P(chi^2_dof > chi2), by the regularised upper incomplete gamma function (series/fraction)."""
    if dof <= 0:
        return math.nan
    a, x = dof / 2.0, chi2 / 2.0
    if x <= 0:
        return 1.0
    gln = math.lgamma(a)
    if x < a + 1:
        term = total = 1.0 / a
        ap = a
        for _ in range(500):
            ap += 1
            term *= x / ap
            total += term
            if abs(term) < abs(total) * 1e-14:
                break
        return max(0.0, 1.0 - total * math.exp(-x + a * math.log(x) - gln))
    b = x + 1 - a
    c = 1e300
    d = 1 / b
    h = d
    for i in range(1, 500):
        an = -i * (i - a)
        b += 2
        d = an * d + b
        d = 1e-300 if abs(d) < 1e-300 else d
        c = b + an / c
        c = 1e-300 if abs(c) < 1e-300 else c
        d = 1 / d
        delta = d * c
        h *= delta
        if abs(delta - 1) < 1e-14:
            break
    return math.exp(-x + a * math.log(x) - gln) * h


def wls(design, y, s):
    """Weighted linear least squares: parameters, covariance, chi^2."""
    w = 1 / s
    A = design * w[:, None]
    cov = np.linalg.inv(A.T @ A)
    beta = cov @ (A.T @ (y * w))
    chi2 = float(np.sum(((design @ beta - y) * w) ** 2))
    return beta, cov, chi2


def fit_constant(y, s):
    beta, cov, chi2 = wls(np.ones((len(y), 1)), y, s)
    dof = len(y) - 1
    return {"X_inf": beta[0], "err": math.sqrt(cov[0, 0]), "chi2": chi2, "dof": dof,
            "pvalue": chi2_sf(chi2, dof)}


def fit_inverse(x, y, s, power=1.0):
    """X = X_inf + b x^-power."""
    beta, cov, chi2 = wls(np.column_stack([np.ones_like(x), x ** -power]), y, s)
    dof = len(y) - 2
    return {"X_inf": beta[0], "err": math.sqrt(cov[0, 0]), "b": beta[1], "b_err": math.sqrt(cov[1, 1]),
            "chi2": chi2, "dof": dof, "pvalue": chi2_sf(chi2, dof)}


def fit_power(x, y, s):
    """X = X_inf + a x^-p: p on a log grid (linear in X_inf, a at each p), errors of all three from
    the covariance of the linearised model at the optimum."""
    if len(x) < 4:
        return None
    best = None
    for p in np.geomspace(0.02, 4.0, 600):
        beta, _, chi2 = wls(np.column_stack([np.ones_like(x), x ** -p]), y, s)
        if best is None or chi2 < best[2]:
            best = (p, beta, chi2)
    p, (x_inf, a), chi2 = best
    jac = np.column_stack([np.ones_like(x), x ** -p, -a * x ** -p * np.log(x)]) / s[:, None]
    try:
        cov = np.linalg.inv(jac.T @ jac)
        errs = np.sqrt(np.abs(np.diag(cov)))
    except np.linalg.LinAlgError:
        errs = np.array([math.inf] * 3)
    dof = len(y) - 3
    return {"X_inf": x_inf, "err": errs[0], "a": a, "a_err": errs[1], "p": p, "p_err": errs[2],
            "chi2": chi2, "dof": dof, "pvalue": chi2_sf(chi2, dof)}


def k_verdict(K, y, s):
    """The verdict and limit of one observable's K series (rules in the module docstring)."""
    out = {"power": None, "inverse": None, "flat": None, "verdict": "too few K", "X_inf": math.nan,
           "err": math.nan}
    keep = s > 0
    K, y, s = K[keep], y[keep], s[keep]
    if len(K) < 3:
        return out
    # flat from K0: the smallest K0 with >= 3 points above it where a constant fits and is stable.
    for i in range(len(K) - 2):
        f = fit_constant(y[i:], s[i:])
        if f["pvalue"] < 0.01:
            continue
        g = fit_constant(y[i + 1:], s[i + 1:])
        moved = abs(g["X_inf"] - f["X_inf"])
        if moved > 0.01 * abs(f["X_inf"]) and moved > 3 * math.hypot(f["err"], g["err"]):
            continue
        f["K0"] = K[i]
        out["flat"] = f
        break
    sel = K >= FIT_K_MIN
    out["power"] = fit_power(K[sel], y[sel], s[sel])
    sel = K >= FIT_INV_K_MIN
    if np.sum(sel) >= 3:
        out["inverse"] = fit_inverse(K[sel], y[sel], s[sel])
    out["measured"] = {k: yy - (out["flat"]["X_inf"] if out["flat"] else y[-1]) for k, yy in zip(K, y)}
    step = y[-1] - y[-2]
    step_se = math.hypot(s[-1], s[-2])
    out["last_step"] = (step, step_se)
    steps = np.diff(y[K >= FIT_K_MIN])
    monotone_end = len(steps) >= 2 and steps[-1] * steps[-2] > 0
    steep = abs(step) > 0.01 * abs(y[-1]) and abs(step) > 3 * step_se and monotone_end
    sign_changes = int(np.sum(steps[1:] * steps[:-1] < 0))
    pw = out["power"]
    if out["flat"] is not None and out["flat"]["K0"] <= K[-3] and not steep:
        out["verdict"] = "flat"
        out["X_inf"], out["err"] = out["flat"]["X_inf"], out["flat"]["err"]
    elif pw is None or pw["pvalue"] < 1e-3 or pw["p"] < 0.1 or not pw["p_err"] < pw["p"]:
        if not steep and sign_changes >= 2 and (pw is None or pw["pvalue"] < 1e-3):
            out["verdict"] = "scatter"
        else:
            out["verdict"] = "steep, no limit" if steep else "no limit"
        if pw is not None:
            out["X_inf"], out["err"] = pw["X_inf"], pw["err"]
    else:
        out["verdict"] = "steep" if steep else "limit"
        out["X_inf"], out["err"] = pw["X_inf"], pw["err"]
        inv = out["inverse"]
        if inv is not None and abs(inv["X_inf"] - pw["X_inf"]) > 3 * math.hypot(inv["err"], pw["err"]):
            out["verdict"] += " (forms disagree)"
    return out


def model_bias(fit, k):
    """The bias X(k) - X_inf the fit says (flat: the limit's own error from K0 on, which bounds an
    unresolved bias; the measured deviation below K0)."""
    if fit["verdict"] == "flat":
        if k >= fit["flat"]["K0"]:
            return fit["err"]
        return fit.get("measured", {}).get(k, fit["err"])
    pw = fit["power"]
    return pw["a"] * k ** -pw["p"]


def k_needed(fit, K, y, s, eps):
    """The smallest K whose bias |X(K) - X_inf| stays below eps |X_inf| (None: not established)."""
    v = fit["verdict"]
    x_inf = fit["X_inf"]
    if v == "flat":
        # the measured values must resolve eps: the limit's error and the typical SE from K0 on
        tail = K >= fit["flat"]["K0"]
        if fit["err"] > eps * abs(x_inf) or np.median(s[tail]) > eps * abs(x_inf):
            return None, "precision not resolved"
        # the smallest K from which every value is within eps of the limit (or within 3 SE of it)
        for i, k in enumerate(K):
            if all(abs(yy - x_inf) <= max(eps * abs(x_inf), 3 * ss) for yy, ss in zip(y[i:], s[i:])):
                return k, ""
        return None, "precision not resolved"
    if v.split(" (")[0] in ("limit", "steep"):
        pw = fit["power"]
        if fit["err"] > eps * abs(x_inf):
            return None, "precision not resolved"
        k_eps = (abs(pw["a"]) / (eps * abs(x_inf))) ** (1 / pw["p"])
        return max(k_eps, 1.0), ("extrapolated" if k_eps > K[-1] else "")
    return None, v


# ---- Formatting ------------------------------------------------------------------------------

def fmt(m, s=None):
    if m is None or not np.isfinite(m):
        return "–"
    if s is None or not np.isfinite(s) or s <= 0:
        return f"{m:.4g}"
    digits = max(0, 1 - int(math.floor(math.log10(s))))
    digits = min(digits, 8)
    return f"{m:.{digits}f} ± {s:.{digits}f}" if digits else f"{m:.0f} ± {s:.0f}"


def fmt_k(k):
    if k is None:
        return "–"
    if k >= 1e5:
        return f"{k:.1e}"
    return f"{k:.0f}" if k >= 10 else f"{k:.2g}"


def point_label(kn):
    return f"{kn['dim']}D α = {kn['alpha']:g}, φ = {kn['phi']:g}"


def unreliable(group, name):
    """True when the file marks the observable's batch error bar unreliable (a heavy tail)."""
    return any("unreliable" in r.notes.get(name, "") for r in group)


def observable_applies(name, kn):
    return not (name == "Y" and kn["alpha"] < Y_ALPHA_MIN)


# ---- Series ----------------------------------------------------------------------------------

def best_per(runs, knob):
    """Group runs by knob value; per value the most precise run (largest cost)."""
    by = {}
    for r in runs:
        v = r.knobs[knob]
        if v not in by or r.cost > by[v].cost:
            by[v] = r
    return [by[v] for v in sorted(by)]


def series(runs, vary, free=("production", "replicas"), min_len=2, require_defaults=True):
    groups = defaultdict(list)
    for r in runs:
        if require_defaults and any(r.knobs[k] != v for k, v in KNOB_DEFAULTS.items()
                                    if k not in vary and not (k in ("guard", "angle") and
                                                              r.knobs["guard"] == "inactive")):
            continue
        groups[r.key(drop=tuple(vary) + tuple(free))].append(r)
    out = []
    for key, group in groups.items():
        chosen = best_per(group, vary[0])
        if len(chosen) >= min_len:
            out.append(chosen)
    out.sort(key=lambda g: (g[0].knobs["dim"], g[0].knobs["phi"], g[0].knobs["alpha"], g[0].knobs["N"],
                            g[0].knobs["K"]))
    return out


def arrays(group, knob, name):
    x = np.array([r.knobs[knob] for r in group], float)
    y = np.array([r.get(name)[0] for r in group])
    s = np.array([r.get(name)[1] for r in group])
    ok = np.isfinite(y) & np.isfinite(s)
    return x[ok], y[ok], s[ok]


# ---- The page --------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+")
    ap.add_argument("--doc", default=os.path.join(os.path.dirname(__file__), "..", "docs",
                                                  "speed-vs-accuracy.md"))
    ap.add_argument("--command", default=None, help="the command line quoted on the page")
    a = ap.parse_args()
    runs = read_runs(a.results)
    if not runs:
        ap.error("no runs")
    doc = os.path.abspath(a.doc)
    figdir = os.path.splitext(doc)[0]
    os.makedirs(figdir, exist_ok=True)
    figrel = os.path.basename(figdir)
    names = []
    for name, label, fallback in OBSERVABLES:
        present = [observable_name(r.values, name, fallback) for r in runs]
        chosen = name if name in present else (fallback if fallback in present else None)
        if chosen:
            names.append((chosen, label if chosen == name else chosen.replace("_", " ")))

    L = []
    w = L.append
    w("# Speed against accuracy: K, N and the other run knobs\n")
    w("Generated by `analysis/speed_accuracy.py` from the scan `jobs/scans/speed-accuracy-*.tsv` "
      "(options `jobs/scans/speed-accuracy.ini`), run on a workstation by")
    w("\n    " + (a.command or "jobs/speed_accuracy.sh --jobs 2") + "\n")
    w(f"({len(runs)} runs after pooling identical settings; "
      f"{sum(r.cost for r in runs) / 60:.0f} core-minutes in all). Do not edit by hand: "
      "rerun the script. A smoke version (`jobs/scans/speed-accuracy-smoke.tsv`) runs in CI "
      "(ctest `speed_accuracy`).\n")
    w("**Method.** " + " ".join(__doc__.split("Fits (")[1].split("\n\n")[0].split()).replace(
        "weighted least squares", "Fits (weighted least squares", 1) + "\n")
    n_cpu = sum(1 for path in a.results if read_cpu(path + ".cpu") is not None)
    w(f"Costs are CPU seconds (user + system) of each run, equilibration included "
      f"({n_cpu} of {len(a.results)} result files have them; the others use the summed "
      "`performance/wall_seconds`); the machine was shared with other jobs, which leaves CPU time "
      "a few tens of percent noisy (caches, frequency); *error per core-second* is s = SE · √(core-seconds), the standard "
      "error one core-second of such runs would give (SE ∝ 1/√cost). B_0_0 appears twice: "
      "`B_0_0`, the plain 1/g_n average, shown but not fitted where the file's verdict says its "
      "error bar is not meaningful (a heavy tail: infinite variance, or a divergent mean; "
      "docs/observables.md, Heavy tails); and `B_0_0_cut0p1`, the value with 1/g_n replaced by "
      "2/x_c below x_c = 0.1 v_E, fitted (it is not the average where the plain one is flagged). "
      f"Y is a contact value that diverges as α → 0: no K limit is fitted to it below α = {Y_ALPHA_MIN}. "
      "The estimator settings are measured in every run rather than set: the cutoff scan "
      "`B_0_0_cut0p1` … `_cut0p003` and the contact grids with their verdicts (docs/observables.md, "
      "Heavy tails and Contact) are in each result file.\n")

    headline_at = len(L)
    # ---- K series
    k_series = series(runs, ["K"], min_len=3)
    fits = {}   # (point key, name) -> verdict dict
    w("## The K dependence\n")
    w("Per point, the measured values against K (N, production and replicas as in each row), the "
      "limit X_inf with the verdict, the fits and the smallest K whose bias |X(K) − X_inf| is below "
      "1 % and 0.1 % of X_inf (from the fitted curve; \"extrapolated\" when beyond the largest K "
      "measured; blank where no limit is established).\n")
    summary_rows = []
    for group in k_series:
        kn = group[0].knobs
        Ks = [r.knobs["K"] for r in group]
        w(f"### {point_label(kn)}, N = {kn['N']}\n")
        w("| observable | " + " | ".join(f"K = {k:g}" for k in Ks) +
          " | X_inf | verdict | power law (K ≥ 3): p, χ²/dof | X_inf + b/K (K ≥ 30): X_inf, χ²/dof "
          "| K for 1 % | K for 0.1 % |")
        w("|---|" + "---|" * (len(Ks) + 6))
        for name, label in names:
            K, y, s = arrays(group, "K", name)
            cells = [fmt(*r.get(name)) for r in group]
            if not observable_applies(name, kn):
                w(f"| {label} | " + " | ".join(cells) + " | – | diverges as α → 0, not fitted | | | | |")
                continue
            if unreliable(group, name):
                w(f"| {label} | " + " | ".join(cells) + " | – | heavy tail, SE unreliable: not fitted "
                  "| | | | |")
                continue
            f = k_verdict(K, y, s)
            fits[(group[0].key(drop=("K", "production", "replicas")), name)] = (f, group)
            pw, inv = f["power"], f["inverse"]
            pcell = (f"{pw['p']:.2f} ± {min(pw['p_err'], 99):.2f}, {pw['chi2']:.1f}/{pw['dof']}"
                     if pw else "–")
            icell = f"{fmt(inv['X_inf'], inv['err'])}, {inv['chi2']:.1f}/{inv['dof']}" if inv else "–"
            ks = []
            for eps in PRECISIONS:
                k, why = k_needed(f, K, y, s, eps)
                ks.append((fmt_k(k) + (f" ({why})" if why else "")) if k is not None else why)
            verdict = f["verdict"] + (f" from K = {f['flat']['K0']:g}" if f["verdict"] == "flat" else "")
            w(f"| {label} | " + " | ".join(cells) + f" | {fmt(f['X_inf'], f['err'])} | {verdict} | "
              f"{pcell} | {icell} | {ks[0]} | {ks[1]} |")
            summary_rows.append((kn, label, name, f, K, y, s))
        w("")
        costs = [r.cost for r in group]
        w("Cost and error per core-second s = SE·√(core-s):\n")
        w("| | " + " | ".join(f"K = {k:g}" for k in Ks) + " |")
        w("|---|" + "---|" * len(Ks))
        w("| core-seconds | " + " | ".join(f"{c:.3g}" for c in costs) + " |")
        w("| collisions per core-second | " + " | ".join(
            f"{r.collisions / r.cost:.3g}" for r in group) + " |")
        for name, label in names:
            if name in ("T_over_TE", "omega_over_omegaE", "b_coll", "R0"):
                w(f"| s({label}) | " + " | ".join(
                    f"{r.get(name)[1] * math.sqrt(r.cost):.2g}" for r in group) + " |")
        w("")

    # ---- verdict overview
    if summary_rows:
        w("## Verdicts at a glance\n")
        pts = []
        for kn, *_ in summary_rows:
            lab = point_label(kn)
            if lab not in pts:
                pts.append(lab)
        w("| observable | " + " | ".join(pts) + " |")
        w("|---|" + "---|" * len(pts))
        for name, label in names:
            cells = []
            for lab in pts:
                row = [f for kn, _, n, f, *_ in summary_rows if n == name and point_label(kn) == lab]
                cells.append(row[0]["verdict"] if row else
                             ("diverges" if name == "Y" else "SE unreliable" if name == "B_0_0" else "–"))
            w(f"| {label} | " + " | ".join(cells) + " |")
        w("")

    # ---- figures: bias against K
    figs = []
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        plt = None
    if plt is not None and k_series:
        ncol = 4
        nrow = math.ceil(len(names) / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(4 * ncol, 3.2 * nrow), squeeze=False)
        alphas = sorted({g[0].knobs["alpha"] for g in k_series})   # one colour per alpha
        for ax, (name, label) in zip(axes.flat, names):
            for gi, group in enumerate(k_series):
                kn = group[0].knobs
                K, y, s = arrays(group, "K", name)
                if len(K) == 0:
                    continue
                f = fits.get((group[0].key(drop=("K", "production", "replicas")), name))
                ref = f[0]["X_inf"] if f and np.isfinite(f[0]["X_inf"]) and f[0]["verdict"].split(" (")[0] in (
                    "flat", "limit", "steep") else y[-1]
                if not np.isfinite(ref) or ref == 0:
                    continue
                style = "-" if kn["phi"] < 0.1 else "--"
                line = ax.errorbar(K, y / ref - 1, s / abs(ref), fmt="o" + style, ms=3, lw=1,
                                   label=point_label(kn), color=f"C{alphas.index(kn['alpha']) % 10}"
                                   if kn["dim"] == 2 else "k")
                if f and f[0]["power"] is not None and f[0]["verdict"].split(" (")[0] in ("limit", "steep"):
                    pw = f[0]["power"]
                    kk = np.geomspace(FIT_K_MIN, max(K[-1], 1000), 50)
                    ax.plot(kk, (pw["X_inf"] + pw["a"] * kk ** -pw["p"]) / ref - 1, ":",
                            color=line[0].get_color(), lw=0.8)
            ax.set_xscale("log")
            ax.axhline(0, color="grey", lw=0.5)
            for eps in PRECISIONS:
                ax.axhspan(-eps, eps, color="grey", alpha=0.15)
            ax.set_title(label, fontsize=9)
            ax.set_xlabel("K")
            ax.set_ylabel("X(K)/X_ref − 1", fontsize=8)
            ax.set_ylim(-0.6, 0.6)
        for ax in axes.flat[len(names):]:
            ax.axis("off")
        handles, labels = axes.flat[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower right", fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(os.path.join(figdir, "bias-vs-K.png"), dpi=90)
        plt.close(fig)
        figs.append(("bias-vs-K.png", "Relative bias X(K)/X_ref − 1 against K, X_ref = X_inf where "
                     "a limit (or flat value) is established, else the value at the largest K. One colour "
                     "per α; solid: φ = 0.05, dashed: φ = 0.2; black: 3D. Dotted: the power-law fits. Grey bands: "
                     "±1 % and ±0.1 %. Clipped at ±60 %."))

    # ---- N series
    n_series = series(runs, ["N"], min_len=2)
    n_needed = defaultdict(list)   # (point, eps) -> [(N_eps, observable)] where a trend is resolved
    if n_series:
        w("## The finite-size trend\n")
        w("X(N) = X_inf + c/N, weighted least squares over all N; N for 1 % (0.1 %) is |c|/(ε|X_inf|) "
          "where c differs from 0 by more than 2 SE, else the trend is not resolved (\"n.r.\"; the "
          "bound is then 2 SE(c)/N at the largest N, as a relative bias). \"c/N fails\": χ² p-value "
          "below 0.001, the trend is not 1/N over this range (2D driven fluids have long-range "
          "velocity correlations, so a slower approach is possible) and X_inf and N_ε are then "
          "optimistic.\n")
        for group in n_series:
            kn = group[0].knobs
            Ns = [r.knobs["N"] for r in group]
            w(f"### {point_label(kn)}, K = {kn['K']:g}\n")
            w("| observable | " + " | ".join(f"N = {n}" for n in Ns) +
              " | X_inf | c | χ²/dof | N for 1 % | N for 0.1 % |")
            w("|---|" + "---|" * (len(Ns) + 5))
            for name, label in names:
                N, y, s = arrays(group, "N", name)
                cells = [fmt(*r.get(name)) for r in group]
                if len(N) < 2 or np.any(s <= 0) or unreliable(group, name):
                    w(f"| {label} | " + " | ".join(cells) + " | | | | | |")
                    continue
                f = fit_inverse(N, y, s)
                ns = []
                for eps in PRECISIONS:
                    if abs(f["b"]) > 2 * f["b_err"] and f["X_inf"] != 0:
                        n_eps = abs(f["b"]) / (eps * abs(f["X_inf"]))
                        ns.append(f"{n_eps:.0f}")
                        if observable_applies(name, kn):
                            n_needed[(point_label(kn) + f", K = {kn['K']:g}", eps)].append((n_eps, label))
                    else:
                        ns.append(f"n.r. (< {200 * f['b_err'] / N[-1] / abs(f['X_inf']):.2g} %)"
                                  if f["X_inf"] else "n.r.")
                chi = f"{f['chi2']:.1f}/{f['dof']}" if f["dof"] > 0 else "–"
                if f["dof"] > 0 and f["pvalue"] < 1e-3:
                    chi += " (c/N fails)"
                w(f"| {label} | " + " | ".join(cells) + f" | {fmt(f['X_inf'], f['err'])} | "
                  f"{fmt(f['b'], f['b_err'])} | {chi} | {ns[0]} | {ns[1]} |")
            w("")
            w("| | " + " | ".join(f"N = {n}" for n in Ns) + " |")
            w("|---|" + "---|" * len(Ns))
            w("| core-seconds | " + " | ".join(f"{r.cost:.1f}" for r in group) + " |")
            w("| replicas × production | " + " | ".join(
                f"{r.knobs['replicas']} × {r.knobs['production']:g}" for r in group) + " |")
            w("")
        if plt is not None:
            fig, axes = plt.subplots(1, len(n_series), figsize=(5 * len(n_series), 3.5), squeeze=False)
            for ax, group in zip(axes.flat, n_series):
                for i, (name, label) in enumerate(names):
                    N, y, s = arrays(group, "N", name)
                    if len(N) < 2 or not observable_applies(name, group[0].knobs) or y[-1] == 0:
                        continue
                    ax.errorbar(1 / N, y / y[-1] - 1, s / abs(y[-1]), fmt="o-", ms=3, lw=1,
                                label=label, color=f"C{i % 10}")
                ax.set_xscale("log")
                ax.set_xlabel("1/N")
                ax.set_ylabel("X(N)/X(N_max) − 1")
                ax.set_title(f"{point_label(group[0].knobs)}, K = {group[0].knobs['K']:g}", fontsize=9)
                ax.axhline(0, color="grey", lw=0.5)
                ax.legend(fontsize=6, ncol=2)
            fig.tight_layout()
            fig.savefig(os.path.join(figdir, "bias-vs-N.png"), dpi=90)
            plt.close(fig)
            figs.append(("bias-vs-N.png", "Finite-size trend: X(N)/X(N_max) − 1 against 1/N."))

    # ---- other knobs
    knob_rows = []
    for knob in ["scheme", "keep_mean", "guard", "angle", "sample_interval"]:
        for group in series(runs, [knob], min_len=2, require_defaults=False):
            kn = group[0].knobs
            others = [k for k in KNOB_DEFAULTS if k != knob]
            if any(len({r.knobs[k] for r in group}) > 1 for k in others):
                continue
            ref = [r for r in group if r.knobs[knob] == KNOB_DEFAULTS[knob]]
            if not ref or any(kn[k] != KNOB_DEFAULTS[k] for k in others if
                              not (k in ("guard", "angle") and kn["guard"] == "inactive")):
                continue
            knob_rows.append((knob, ref[0], [r for r in group if r is not ref[0]]))
    if knob_rows:
        w("## The other knobs\n")
        w("Each knob against its default (synchronous kicks, mean kick subtracted, "
          "rotation-no-recollision at 2.5°, one static sample per mean free time) at the same point, "
          "K and N: the value, its difference from the default in combined SE, and the error per "
          "core-second s relative to the default's.\n")
        for knob, ref, others in knob_rows:
            kn = ref.knobs
            w(f"### {knob} at {point_label(kn)}, K = {kn['K']:g}, N = {kn['N']}\n")
            w(f"| observable | {knob} = {ref.knobs[knob]} (default) | " +
              " | ".join(f"{knob} = {r.knobs[knob]}: value (Δ/SE), s/s_default" for r in others) + " |")
            w("|---|---|" + "---|" * len(others))
            for n, label in names:
                m0, s0 = ref.get(n)
                cells = []
                for r in others:
                    m, s = r.get(n)
                    se = math.hypot(s, s0)
                    if not (np.isfinite(m) and np.isfinite(m0) and se > 0):
                        cells.append("–")
                        continue
                    ratio = (s * math.sqrt(r.cost)) / (s0 * math.sqrt(ref.cost)) if s0 > 0 else math.nan
                    cells.append(f"{fmt(m, s)} ({(m - m0) / se:+.1f}), ×{ratio:.2f}")
                w(f"| {label} | {fmt(m0, s0)} | " + " | ".join(cells) + " |")
            w(f"| core-seconds | {ref.cost:.3g} | " + " | ".join(f"{r.cost:.3g}" for r in others) + " |")
            w("")

    # ---- length and replicas
    len_groups = []
    groups = defaultdict(list)
    for r in runs:
        groups[r.key(drop=("production", "replicas"))].append(r)
    for g in groups.values():
        if len({(r.knobs["production"], r.knobs["replicas"]) for r in g}) >= 3:
            len_groups.append(sorted(g, key=lambda r: r.cost))
    if len_groups:
        w("## Run length and replicas\n")
        w("At fixed K and N, SE against cost: s = SE·√(core-s) should not depend on how the cost is "
          "split into length and replicas (equilibration, 100 collisions per particle per replica, "
          "is part of the cost).\n")
        for g in len_groups:
            kn = g[0].knobs
            w(f"### {point_label(kn)}, K = {kn['K']:g}, N = {kn['N']}\n")
            w("| replicas × production | core-s | " + " | ".join(f"{l}: SE, s" for _, l in names
                                                             if _ in ("T_over_TE", "omega_over_omegaE",
                                                                      "b_coll", "R0")) + " |")
            w("|---|---|" + "---|" * 4)
            for r in g:
                cells = [f"{r.get(n)[1]:.2g}, {r.get(n)[1] * math.sqrt(r.cost):.2g}" for n, _ in names
                         if n in ("T_over_TE", "omega_over_omegaE", "b_coll", "R0")]
                w(f"| {r.knobs['replicas']} × {r.knobs['production']:g} | {r.cost:.1f} | " +
                  " | ".join(cells) + " |")
            w("")

    # ---- error against core-seconds: the knobs' point and one point with K limits
    if plt is not None and k_series:
        two_d = [g for g in k_series if g[0].knobs["dim"] == 2]
        chosen = []
        if two_d:
            chosen.append(min(two_d, key=lambda g: (g[0].knobs["alpha"], g[0].knobs["phi"])))
            mid = [g for g in two_d if 0.5 <= g[0].knobs["alpha"] < 0.8]
            if mid:
                chosen.append(max(mid, key=lambda g: (g[0].knobs["phi"], -g[0].knobs["alpha"])))
        shown = [(n, l) for n, l in names if n in ("omega_over_omegaE", "b_coll", "R0", "T_over_TE",
                                                   "c1sq_coll", "a2")]
        if chosen and shown:
            fig, axes = plt.subplots(len(chosen), len(shown), figsize=(3.6 * len(shown), 3.2 * len(chosen)),
                                     squeeze=False)
            W = np.geomspace(0.1, 1e5, 100)
            for row, group in zip(axes, chosen):
                kn = group[0].knobs
                by_k = {r.knobs["K"]: r for r in group}
                for ax, (name, label) in zip(row, shown):
                    f = fits.get((group[0].key(drop=("K", "production", "replicas")), name))
                    has_limit = f and f[0]["verdict"].split(" (")[0] in ("flat", "limit", "steep")
                    x_ref = f[0]["X_inf"] if has_limit else by_k[max(by_k)].get(name)[0]
                    if not (np.isfinite(x_ref) and x_ref != 0):
                        ax.axis("off")
                        continue
                    for i, r in enumerate(group):
                        m, s = r.get(name)
                        if not (np.isfinite(s) and s > 0):
                            continue
                        bias = model_bias(f[0], r.knobs["K"]) if has_limit else m - x_ref
                        sc = s * math.sqrt(r.cost)
                        ax.plot(W, np.sqrt(bias ** 2 + sc ** 2 / W) / abs(x_ref), color=f"C{i}",
                                label=f"K = {r.knobs['K']:g}", lw=1, ls="-" if has_limit else "--")
                        ax.plot([r.cost], [math.hypot(bias, s) / abs(x_ref)], "o", color=f"C{i}", ms=3)
                    for g in len_groups:
                        if g[0].knobs["alpha"] != kn["alpha"] or g[0].knobs["phi"] != kn["phi"]:
                            continue
                        ax.plot([r.cost for r in g], [r.get(name)[1] / abs(x_ref) for r in g], "k^", ms=4,
                                label=f"SE only, K = {g[0].knobs['K']:g}")
                    ax.set_xscale("log")
                    ax.set_yscale("log")
                    ax.set_xlabel("core-seconds")
                    ax.set_ylabel("relative error")
                    for eps in PRECISIONS:
                        ax.axhline(eps, color="grey", lw=0.5, ls=":")
                    ax.set_title(f"{label}, {point_label(kn)}" + ("" if has_limit else "\n(bias vs largest K: a lower bound)"),
                                 fontsize=8)
                row[0].legend(fontsize=6)
            fig.tight_layout()
            fig.savefig(os.path.join(figdir, "error-vs-cost.png"), dpi=80)
            plt.close(fig)
            figs.append(("error-vs-cost.png", "Total relative error √(bias(K)² + s(K)²/cost)/|X_ref| "
                         "against core-seconds, log-log, one curve per K (s from the run at that K; dots: "
                         "the runs themselves). Solid where a limit is established: X_ref = X_inf and the "
                         "bias that of the fit (a K^-p; for a flat observable the limit's own error "
                         "from K0 on, the measured deviation below); "
                         "dashed where none is: X_ref is then the value at the largest K, and the curve's "
                         "floor a lower bound on the bias. Triangles: the measured SE of the "
                         "length/replica runs (the knob of run length and replicas)."))

    # ---- recommendations
    if summary_rows:
        w("## Recommendations\n")
        w("Per point, the cheapest K whose bias stays below the precision ε for every observable "
          "with an established limit (the largest of their K_ε; the observables without a limit "
          "are listed, since no K certifies them), and the cost at that K for a standard error of "
          "ε/2 relative: core-seconds = (s/(ε|X|/2))² with s the error per core-second at the "
          "next measured K ≥ K_ε, for the costliest observable, and the production it means at "
          "N = 1024 (total collisions per particle over all replicas; split it over at least 2 "
          "replicas). The N trend above says whether N = 1024 meets ε.\n")
        w("| point | ε | K (for the certified observables) | set by | not certified: no limit (reason), or X_inf known to worse than ε | core-seconds (SE = ε/2) | "
          "collisions per particle | set by |")
        w("|---|---|---|---|---|---|---|---|")
        by_point = defaultdict(list)
        for row in summary_rows:
            by_point[point_label(row[0])].append(row)
        for lab, rows in by_point.items():
            group = [g for g in k_series if point_label(g[0].knobs) == lab][0]
            for eps in PRECISIONS:
                kmax, kby, missing = 0.0, "", []
                for kn, label, name, f, K, y, s in rows:
                    k, why = k_needed(f, K, y, s, eps)
                    if k is None:
                        missing.append(label if why == "precision not resolved" else f"{label} ({why})")
                    elif k > kmax:
                        kmax, kby = k, label + (" (extrapolated)" if why else "")
                if kmax == 0:
                    w(f"| {lab} | {eps:g} | – | | {', '.join(missing)} | | | |")
                    continue
                Ks = [r.knobs["K"] for r in group]
                above = [r for r in group if r.knobs["K"] >= kmax] or [group[-1]]
                r = above[0]
                cost, cby = 0.0, ""
                for kn, label, name, f, K, y, s in rows:
                    if f["verdict"].split(" (")[0] not in ("flat", "limit", "steep"):
                        continue
                    m, se = r.get(name)
                    if not (np.isfinite(se) and se > 0 and f["X_inf"]):
                        continue
                    c = (se * math.sqrt(r.cost) / (eps * abs(f["X_inf"]) / 2)) ** 2
                    if c > cost:
                        cost, cby = c, label
                per_particle = cost * r.collisions / r.cost / r.knobs["N"]
                w(f"| {lab} | {eps:g} | {fmt_k(kmax)}{' (> largest K)' if kmax > Ks[-1] else ''} | "
                  f"{kby} | {', '.join(missing) or '–'} | {cost:.3g} (at K = {r.knobs['K']:g}) | "
                  f"{per_particle:.3g} | {cby} |")
        w("")

    if n_needed:
        w("N: the smallest N whose finite-size bias |c|/N stays below ε, for the observable that "
          "needs the largest (only trends resolved at 2 SE count; at this K):\n")
        w("| point | ε | N | set by |")
        w("|---|---|---|---|")
        for (lab, eps), rows in sorted(n_needed.items()):
            n_eps, label = max(rows)
            w(f"| {lab} | {eps:g} | {n_eps:.0f} | {label} |")
        w("")

    # ---- K for the paper's scans, and the paper's values against K
    if summary_rows:
        grid = sorted({r.knobs["K"] for g in k_series for r in g})
        w("## K for the paper's scans\n")
        w("Per α (2D points), the largest over φ of the 1 % K of the table above, rounded up to a "
          "measured K; where an observable has no limit (or is still steep at the largest K) no K "
          "certifies 1 %, and the largest K measured is the choice, with those observables listed "
          "(quote K with them).\n")
        w("| α | K for 1 % | set by | K-dependent at every K measured |")
        w("|---|---|---|---|")
        for alpha in sorted({kn["alpha"] for kn, *_ in summary_rows if kn["dim"] == 2}):
            kmax, kby, nolimit = 0.0, "", set()
            for kn, label, name, f, K, y, s_ in summary_rows:
                if kn["dim"] != 2 or kn["alpha"] != alpha:
                    continue
                k, why = k_needed(f, K, y, s_, 0.01)
                if k is None:
                    if why not in ("precision not resolved", "scatter"):
                        nolimit.add(label)
                elif k > kmax:
                    kmax, kby = k, f"{label} at φ = {kn['phi']:g}"
            on_grid = [g for g in grid if g >= kmax]
            choice = on_grid[0] if on_grid and not nolimit else grid[-1]
            w(f"| {alpha:g} | {choice:g}{' (largest measured)' if choice == grid[-1] and (nolimit or not on_grid) else ''} "
              f"| {kby or '–'} | {', '.join(sorted(nolimit)) or '–'} |")
        w("")
        # The paper's MD values at alpha = 0: R0 at phi = 0.2 (its Table and Sec. III E); <b> and
        # <c1^2>_coll from its Sec. III (figures whose phi is not restated): both phi shown.
        paper = [("R0", 0.0, 0.2, 0.52, "R0 = 52 % (Sec. III E, φ = 0.2)"),
                 ("b_coll", 0.0, 0.05, 0.75, "⟨b⟩ ≈ 0.75"), ("b_coll", 0.0, 0.2, 0.75, "⟨b⟩ ≈ 0.75"),
                 ("c1sq_coll", 0.0, 0.05, 0.7, "⟨c1²⟩_coll ≈ 0.7"),
                 ("c1sq_coll", 0.0, 0.2, 0.7, "⟨c1²⟩_coll ≈ 0.7")]
        rows_out = []
        for name, alpha, phi, value, text in paper:
            for g in k_series:
                kn = g[0].knobs
                if kn["dim"] != 2 or kn["alpha"] != alpha or kn["phi"] != phi:
                    continue
                K, y, s_ = arrays(g, "K", name)
                cross = "not reached at any K measured"
                for i in range(len(K) - 1):
                    if (y[i] - value) * (y[i + 1] - value) <= 0 and y[i] != y[i + 1]:
                        t = (value - y[i]) / (y[i + 1] - y[i])
                        cross = f"K ≈ {math.exp(math.log(K[i]) + t * math.log(K[i + 1] / K[i])):.0f}"
                        break
                rows_out.append(f"| {text} | α = {alpha:g}, φ = {phi:g} | "
                                + ", ".join(f"{fmt(m, e)} (K = {k:g})" for k, m, e in zip(K, y, s_)
                                            if k in (10, 100, 1000)) + f" | {cross} |")
        if rows_out:
            w("The paper's α = 0 values against K (log-linear interpolation between measured K):\n")
            w("| paper | point | measured | where the paper's value is met |")
            w("|---|---|---|---|")
            L.extend(rows_out)
            w("")

    for fname, caption in figs:
        w(f"![{fname}]({figrel}/{fname})\n")
        w(f"*{caption}*\n")

    # ---- the headline, at the top: the K dependence per point, from the tables below
    H = []
    if k_series:
        H.append("## Headline\n")
        H.append("Per point, four collisional statistics at K = 10 and at the largest K measured "
                 "(N = 1024 unless stated), and the observables for which no K limit is established "
                 "(verdict no limit or steep; rules above).")
        for n in ("T_over_TE", "p_over_pE", "energy_balance"):
            rows = [(kn, f) for kn, label, name, f, *_ in summary_rows if name == n]
            if not rows:
                continue
            flat = [f["flat"]["K0"] for kn, f in rows if f["verdict"] == "flat"]
            other = [f"{point_label(kn)}: {f['verdict']}" for kn, f in rows if f["verdict"] != "flat"]
            H[-1] += (f" {dict(names)[n]}: flat at {len(flat)} of {len(rows)} points"
                      + (f", from K = {max(flat):g} at the latest" if flat else "")
                      + (f" ({'; '.join(other)})" if other else "") + ".")
        H[-1] += "\n"
        show = [n for n in ("omega_over_omegaE", "b_coll", "R0", "c1sq_coll") if any(n == m for m, _ in names)]
        H.append("| point | K_max | " + " | ".join(f"{dict(names)[n]}: K = 10 → K_max" for n in show) +
                 " | no K limit |")
        H.append("|---|---|" + "---|" * (len(show) + 1))
        for group in k_series:
            kn = group[0].knobs
            by_k = {r.knobs["K"]: r for r in group}
            kmax = max(by_k)
            cells = []
            for n in show:
                a10 = by_k.get(10.0)
                cells.append((fmt(*a10.get(n)) if a10 else "–") + " → " + fmt(*by_k[kmax].get(n)))
            bad = [label for kn2, label, name, f, *_ in summary_rows
                   if kn2 == kn and f["verdict"].split(" (")[0] in ("no limit", "steep", "steep, no limit")]
            H.append(f"| {point_label(kn)}{'' if kn['N'] == 1024 else f', N = {kn[chr(78)]}'} | {kmax:g} | "
                     + " | ".join(cells) + f" | {', '.join(bad) or '–'} |")
        H.append("")
    L[headline_at:headline_at] = H

    with open(doc, "w") as fh:
        fh.write("\n".join(L) + "\n")
    print(f"speed_accuracy: wrote {doc} ({len(runs)} runs, {len(figs)} figures in {figdir})")


if __name__ == "__main__":
    main()
