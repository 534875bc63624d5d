#!/usr/bin/python3
"""Draws every figure of the paper for which a kickgas result file has data.

    analysis/figures.py RESULT.h5 --out DIR [--only fig03,fig11] [--dpi 110]

Each figure carries its kinetic-theory curve, from the C++ only: the reference values and
theory densities the result file carries (include/kickgas/observable_info.hpp) and smooth curves
from `kickgas theory` (the binary is found as kickgas_results.kickgas_binary says; docs/theory.md) and the error bars the file has (standard errors of the batch means for scalars,
Poisson errors for histogram bins). Figures whose data are missing are skipped with a reason,
printed here and listed in the report. docs/analysis.md describes every figure.

Figures against alpha overlay all scans of the file (one colour per (phi, N, K)); figures with
several quantities, and the distributions, are drawn once per scan, named ..._phi0.05 etc.
"""
import argparse
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kickgas_results as kr  # noqa: E402
MAX_SNAPSHOT_POINTS = 3
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


class FigureResult:
    """One figure (or the reason it was not drawn). `fig` is a matplotlib Figure or None."""

    def __init__(self, key, title, caption, fig=None, skipped=None, notes=None):
        self.key, self.title, self.caption = key, title, caption
        self.fig, self.skipped, self.notes = fig, skipped, list(notes or [])
        self.path = None


# ---- Helpers ------------------------------------------------------------------------------

def _dim(points):
    return int(points[0].get("dim", 2)) if points else 2


def _curve(d, phi, name):
    """(alpha grid, kickgas's reference of `name` on it): the smooth theory line of a figure."""
    return kr.theory_reference_curve(d, phi, name)


def _chi_E(gp):
    """chi_E of a scan (eq. vlcs), as kickgas wrote it in the point attributes."""
    return float(gp[0]["chi_E"])


def _distributions(d, phi, alphas):
    """`kickgas theory` densities of the histograms at the given alphas (per-alpha Sonine curves)."""
    return kr.theory_curves(d, phi, alphas=sorted(alphas), curves=("distributions",))["distributions"]


def vs_alpha(points, name):
    """(alpha, mean, stderr) arrays of a canonical observable over points that have it."""
    a, m, e = [], [], []
    for p in points:
        o = kr.observable(p, name)
        if o is not None:
            a.append(p["alpha"])
            m.append(o[0])
            e.append(o[1] if np.isfinite(o[1]) else 0.0)
    return np.array(a), np.array(m), np.array(e)


def _errorbar(ax, a, m, e, **kw):
    kw.setdefault("capsize", 2)
    kw.setdefault("ms", 5)
    kw.setdefault("lw", 1)
    return ax.errorbar(a, m, yerr=e, **kw)


def _ratio(m1, e1, m2, e2):
    """m1/m2 with the error for independent m1, m2."""
    r = m1 / m2
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.abs(r) * np.sqrt((e1 / m1) ** 2 + (e2 / m2) ** 2)
    return r, np.nan_to_num(err)


def _tag(key, keys):
    """File-name tag for a scan group: phi only, unless two groups share phi."""
    phi, N, K, d = key
    tag = f"phi{phi:g}"
    if sum(1 for k in keys if k[0] == phi) > 1:
        tag += f"_N{N}_K{K:g}_d{d}"
    return tag


def _alpha_colors(points):
    cmap = plt.get_cmap("viridis")
    return {p["name"]: cmap(0.9 * p["alpha"]) for p in points}


def _hist(p, name):
    """The histogram `name` of point p if it has any entries, else None."""
    h = p["histograms"].get(name)
    return h if h is not None and h.total > 0 else None


def _profile_xy(pr):
    """r, value, error of a profile restricted to finite values (empty bins are NaN)."""
    ok = np.isfinite(pr.value)
    err = None if pr.error is None else np.nan_to_num(pr.error[ok])
    return pr.r[ok], pr.value[ok], err


def _finish(ax, xlabel=r"$\alpha$", ylabel=None, legend=True, **legend_kw):
    ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if legend and ax.get_legend_handles_labels()[0]:
        legend_kw.setdefault("fontsize", 7)
        ax.legend(**legend_kw)
    ax.grid(alpha=0.3)


def _hist_plot(ax, h, color, label, scale_x=1.0, scale_y=1.0):
    ax.errorbar(h.centers * scale_x, h.density * scale_y, yerr=h.density_err * scale_y, fmt="o", ms=2.5,
                lw=0.8, color=color, label=label, capsize=0)


def _contact_values(p):
    """Y, Y(-), Y(+), chi(-): {name: (value, err, source)} from observables, else from the pair
    profiles (straight-line extrapolation to r = sigma, kickgas_results.extrapolate_to_contact)."""
    out = {}
    for name, prof in (("Y", "g_r"), ("Y_minus", "g_r_minus"), ("Y_plus", "g_r_plus")):
        o = kr.observable(p, name)
        if o is not None:
            out[name] = (o[0], o[1] if np.isfinite(o[1]) else 0.0, "file")
        elif prof in p["profiles"]:
            v, e = kr.extrapolate_to_contact(p["profiles"][prof])
            if np.isfinite(v):
                out[name] = (v, e, "extrapolated")
    o = kr.observable(p, "chi_minus")
    if o is not None:
        out["chi_minus"] = (o[0], o[1] if np.isfinite(o[1]) else 0.0, "file")
    else:
        b = kr.observable(p, "B_0_0")
        if b is not None:
            chi = float(p["chi_E"])
            out["chi_minus"] = (chi * b[0], chi * (b[1] if np.isfinite(b[1]) else 0.0), "chi_E B_00")
    return out


def _contact_series(points, name):
    a, m, e, src = [], [], [], set()
    for p in points:
        c = _contact_values(p).get(name)
        if c is not None:
            # An error bar the point's verdict calls not meaningful is not drawn.
            meaningful = p["observables"].get(name, {}).get("stderr_meaningful", True)
            a.append(p["alpha"]), m.append(c[0]), e.append(c[1] if meaningful else 0.0), src.add(c[2])
    return np.array(a), np.array(m), np.array(e), src


# ---- Figures against alpha (all scans together) ----------------------------------------------

def fig_temperature_omega(res):
    pts = res["points"]
    cap = ("Fig. 1. Left: kinetic temperature T/T_E against alpha; Enskog theory T = T_E (eq. T-Ensk) "
           "is the dashed line at 1. Right: collision frequency omega/omega_E (filled), Enskog = 1 "
           "(eq. omega-Ensk, at T_E); the dotted lines are the Enskog frequency at the measured "
           "temperature, omega_E(T)/omega_E = sqrt(T/T_E); open symbols omega/omega_E(T), whose "
           "Enskog value is 1 (it includes the undriven alpha = 1 point, where T_E is undefined). "
           "Error bars: standard errors of the batch means.")
    if not (kr.has_any(pts, ["T_over_TE", "omega_over_omegaE", "omega_over_omegaE_T"])):
        return FigureResult("fig01_T_omega", "T/T_E and omega/omega_E", cap,
                            skipped="no T_over_TE / omega_over_omegaE / omega_over_omegaE_T")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    groups = kr.scan_groups(pts)
    for i, (key, gp) in enumerate(groups.items()):
        c = COLORS[i % len(COLORS)]
        lab = kr.group_label(key)
        a, m, e = vs_alpha(gp, "T_over_TE")
        if a.size:
            _errorbar(a1, a, m, e, fmt="o-", color=c, label=lab)
        a, m, e = vs_alpha(gp, "omega_over_omegaE")
        if a.size:
            _errorbar(a2, a, m, e, fmt="o-", color=c, label=lab + r": $\omega/\omega_E$")
        at, mt, _ = vs_alpha(gp, "T_over_TE")
        if at.size:
            a2.plot(at, np.sqrt(mt), ":", color=c, lw=1, label=lab + r": $\sqrt{T/T_E}$ (Enskog at T)")
        a, m, e = vs_alpha(gp, "omega_over_omegaE_T")
        if a.size:
            _errorbar(a2, a, m, e, fmt="s", mfc="none", color=c, label=lab + r": $\omega/\omega_E(T)$")
    for ax in (a1, a2):
        ax.axhline(1.0, color="k", ls="--", lw=1, label="Enskog")
    a1.set_title(r"$T/T_E$")
    a2.set_title(r"$\omega/\omega_E$")
    _finish(a1, ylabel=r"$T/T_E$")
    _finish(a2, ylabel=r"$\omega/\omega_E$")
    fig.tight_layout()
    return FigureResult("fig01_T_omega", "Temperature and collision frequency", cap, fig)


def fig_a2(res):
    pts = res["points"]
    cap = ("Fig. 2. Fourth cumulant a2 = <c^4>/(d(d+2)/4) - 1 (eq. cumul) against alpha; the line is "
           "the first Sonine approximation, eq. a2 (density independent). Error bars: standard errors.")
    if not kr.has_any(pts, ["a2"]):
        return FigureResult("fig02_a2", "a2", cap, skipped="no a2 observable")
    d = _dim(pts)
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, (key, gp) in enumerate(kr.scan_groups(pts).items()):
        a, m, e = vs_alpha(gp, "a2")
        if a.size:
            _errorbar(ax, a, m, e, fmt="o", color=COLORS[i % len(COLORS)], label="MD " + kr.group_label(key))
    ax.plot(*_curve(d, pts[0]["phi"], "a2"), "k-", lw=1.2, label=f"eq. a2 (d={d})")
    ax.axhline(0.0, color="gray", lw=0.5)
    _finish(ax, ylabel=r"$a_2$")
    fig.tight_layout()
    return FigureResult("fig02_a2", "Fourth cumulant a2", cap, fig)


def fig_energy_balance(res):
    pts = res["points"]
    cap = ("Energy balance: collisional energy loss divided by the injected power, against alpha; "
           "exactly 1 in the steady state (eq. gammadef, equivalent to B_33 = 1). A check of the run, "
           "not a figure of the paper.")
    if not kr.has_any(pts, ["energy_balance"]):
        return FigureResult("extra_energy_balance", "Energy balance", cap, skipped="no energy_balance")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for i, (key, gp) in enumerate(kr.scan_groups(pts).items()):
        a, m, e = vs_alpha(gp, "energy_balance")
        if a.size:
            _errorbar(ax, a, m, e, fmt="o", color=COLORS[i % len(COLORS)], label=kr.group_label(key))
    ax.axhline(1.0, color="k", ls="--", lw=1, label="exact: 1")
    _finish(ax, ylabel="loss / injected power")
    fig.tight_layout()
    return FigureResult("extra_energy_balance", "Energy balance", cap, fig)


# ---- Figures per scan --------------------------------------------------------------------

def _status(p, name):
    return p["observables"].get(name, {}).get("status", "")


def _diverges(p, name):
    """True when the file's verdict on a contact value says it has no plateau (docs/observables.md,
    "Contact"): any status other than "converged"."""
    status = _status(p, name)
    return bool(status) and "converged" not in status


def _contact_panels(axes, sel, colors, chi):
    """g near contact against r - sigma on log axes: (c) all pairs, log grid (points) and the
    0.002 sigma grid (line); (d) approaching (dashed) and receding (solid) pairs on the log grid."""
    ac, ad = axes
    for p in sel:
        col, lab = colors[p["name"]], f"alpha={p['alpha']:g}"
        c = p["contact"]
        if "" in c.get("log", {}):
            pr = c["log"][""]
            ok = pr.value > 0
            ac.errorbar(pr.r[ok], pr.value[ok], yerr=None if pr.error is None else pr.error[ok], fmt="o", ms=3,
                        lw=0.8, color=col, label=lab + (f" ({_status(p, 'Y')})" if _diverges(p, "Y") else ""))
        if "" in c.get("fine", {}):
            pr = c["fine"][""]
            ok = pr.value > 0
            ac.plot(pr.r[ok], pr.value[ok], "-", lw=0.8, color=col)
        for side, ls in (("_minus", "--"), ("_plus", "-")):
            if side in c.get("log", {}):
                pr = c["log"][side]
                ok = pr.value > 0
                ad.plot(pr.r[ok], pr.value[ok], ls, marker=".", ms=3, lw=0.8, color=col,
                        label=lab if side == "_plus" else None)
    for ax in (ac, ad):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axhline(chi, color="k", ls=":", lw=0.8)
        ax.set_ylim(bottom=0.3)  # noisy bins whose error bar reaches 0 would stretch the axis
    ac.set_title("(c) near contact: log grid (points), 0.002 grid (lines)")
    ad.set_title("(d) approaching g(-) dashed, receding g(+) solid")
    _finish(ac, xlabel=r"$(r-\sigma)/\sigma$", ylabel=r"$g$")
    _finish(ad, xlabel=r"$(r-\sigma)/\sigma$")


def fig_g_r(key, gp, tag):
    k = f"fig03_g_r_{tag}"
    cap = (f"Fig. 3 ({kr.group_label(key)}). Pair distribution g(r) against r/sigma for each alpha; the "
           "arrow marks the contact value of elastic hard disks at the same density, chi_E of eq. vlcs "
           "(Verlet-Levesque; Carnahan-Starling in 3D). (a) the whole range (logarithmic when the contact "
           "value is large), (b) a zoom on the shells. When the file has the near-contact grids: (c) g "
           "against r - sigma on logarithmic axes, the logarithmic grid (5 bins per decade; the leftmost "
           "point is r - sigma < 1e-7 with the round-off overlaps) and the 0.002 sigma grid, the dotted line "
           "chi_E; the legend gives the contact verdict where it is not 'converged'; (d) the same for "
           "approaching and receding pairs. Error bars: standard errors of the per-batch rows.")
    sel = [p for p in gp if "g_r" in p["profiles"]]
    if not sel:
        return FigureResult(k, "g(r)", cap, skipped="no g_r histogram")
    colors = _alpha_colors(sel)
    near = [p for p in sel if p.get("contact", {}).get("log")]
    if near:
        fig, axes = plt.subplots(2, 2, figsize=(10, 8))
        a1, a2, a3, a4 = axes.ravel()
    else:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    notes = set()
    chi = _chi_E(sel)
    for p in sel:
        pr = p["profiles"]["g_r"]
        notes.add(pr.method)
        r, v, e = _profile_xy(pr)
        for ax in (a1, a2):
            ax.errorbar(r, v, yerr=e, fmt="-", lw=1, color=colors[p["name"]], label=f"alpha={p['alpha']:g}")
    top = max(float(np.nanmax(p["profiles"]["g_r"].value)) if np.isfinite(p["profiles"]["g_r"].value).any()
              else 1.0 for p in sel)
    if top > 5.0 * chi:
        a1.set_yscale("log")
    a2.set_ylim(0.0, 2.0 * chi)
    for ax in (a1, a2):
        ax.annotate(f"EHD contact chi_E={chi:.3f}", xy=(1.0, chi), xytext=(1.4, 1.45 * chi),
                    arrowprops=dict(arrowstyle="->"), fontsize=8)
        ax.axhline(1.0, color="gray", lw=0.5)
    a1.set_title("(a) g(r)" if near else "g(r)")
    a2.set_title("(b) zoom" if near else "zoom")
    _finish(a1, xlabel=r"$r/\sigma$", ylabel=r"$g(r)$")
    _finish(a2, xlabel=r"$r/\sigma$", legend=False)
    if near:
        _contact_panels((a3, a4), near, colors, chi)
    fig.tight_layout()
    return FigureResult(k, f"g(r), {kr.group_label(key)}", cap, fig,
                        notes=[f"g(r) normalisation: {m}" for m in sorted(notes)])


N_CONTACT = [(f"n_contact_1em{m}", 10.0 ** -m) for m in range(6, 0, -1)]


def fig_contact(key, gp, tag):
    k = f"fig04_contact_{tag}"
    cap = (f"Fig. 4 ({kr.group_label(key)}). (a) Static contact values Y, Y(-), Y(+) (extrapolated g(r), "
           "g(-)(r), g(+)(r) at r -> sigma; eq. sumY: Y = (Y(-) + Y(+))/2) and the dynamic chi(-) = chi_E "
           "B_00 (eq. g-min-coll); the dashed line is the elastic value chi_E (eq. vlcs). Open markers: the "
           "file's verdict finds no plateau at contact (status divergent, narrow plateau or unresolved), "
           "so the value depends on the bin width and is not a contact value. Small markers beside chi(-): "
           "its cutoff scan, 1/|v12.n| replaced by 2/x_c below x_c = 0.1, 0.03, 0.01, 0.003 v_E "
           "(docs/observables.md, Heavy tails). (b) chi(-)/Y(-), "
           "to be compared with 1, and Y(-)/Y(+), to be compared with the dynamic ratio "
           "chi(-)/chi(+) = alpha (eq. unc-min, dashed diagonal). Error bars: standard errors (ratios: "
           "propagated as if independent). (c), when the file has it: the cumulative contact excess, "
           "n(delta) (mean number of neighbours closer than sigma + delta) over its elastic value "
           "2 pi n chi_E delta (1 + delta/2) (3D: 4 pi n chi_E delta (1 + delta + delta^2/3)), i.e. the mean "
           "of g/chi_E over the shell; it stays finite where g diverges.")
    series = {n: _contact_series(gp, n) for n in ("Y", "Y_minus", "Y_plus", "chi_minus")}
    if not any(s[0].size for s in series.values()):
        return FigureResult(k, "Contact values", cap, skipped="no Y, Y_minus, Y_plus, chi_minus, B_0_0 or g_r")
    excess = [p for p in gp if all(kr.observable(p, n) is not None for n, _ in N_CONTACT)]
    if excess:
        fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4))
    else:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    styles = {"Y": ("o", "Y"), "Y_minus": ("v", "Y(-)"), "Y_plus": ("^", "Y(+)"), "chi_minus": ("s", "chi(-)")}
    notes = []
    for i, (n, (a, m, e, src)) in enumerate(series.items()):
        if a.size:
            mk, lab = styles[n]
            color = COLORS[i % len(COLORS)]
            _errorbar(a1, a, m, e, fmt=mk + "-", color=color,
                      label=lab + (" [extrapolated]" if "extrapolated" in src else ""))
            bad = np.array([_diverges(p, n) for p in gp if _contact_values(p).get(n) is not None])
            if bad.size == a.size and bad.any():
                a1.plot(a[bad], m[bad], mk, ms=9, mfc="white", mec=color, zorder=3)
            if "extrapolated" in src:
                notes.append(f"{lab}: extrapolated from the g(r) histogram (straight line through the "
                             "first bins, kickgas_results.extrapolate_to_contact)")
    # The collision-rate route's cutoff scan (docs/observables.md, "Heavy tails"): at small alpha
    # chi(-) is an average of 1/|v12.n| that depends on the cutoff.
    chi_color = COLORS[list(series).index("chi_minus") % len(COLORS)]
    scanned = False
    for j, (cut, marker) in enumerate(CUTOFF_MARKERS.items()):
        ca, cm, ce = vs_alpha(gp, f"chi_minus_cut{cut}")
        if ca.size:
            _errorbar(a1, ca + CUTOFF_SHIFT * (j + 1), cm, ce, fmt=marker, color=chi_color, ms=3.5, alpha=0.7)
            scanned = True
    if scanned:
        for cut, marker in CUTOFF_MARKERS.items():
            a1.plot([], [], marker, color=chi_color, ms=3.5, ls="none", label=f"chi(-), cut {cut.replace('p', '.')} v_E")
    a1.axhline(_chi_E(gp), color="k", ls="--", lw=1, label="chi_E (EHD)")
    if max((s[1].max() for s in series.values() if s[1].size), default=1.0) > 20:
        a1.set_yscale("log")
    a1.set_title("(a) contact values (open: no plateau)")
    _finish(a1, ylabel="pair correlation at contact")
    by_alpha = {p["alpha"]: _contact_values(p) for p in gp}
    rows = [(al, c) for al, c in sorted(by_alpha.items())]
    have = False
    ra = [(al, c["chi_minus"], c["Y_minus"]) for al, c in rows if "chi_minus" in c and "Y_minus" in c]
    if ra:
        al = np.array([x[0] for x in ra])
        r, e = _ratio(np.array([x[1][0] for x in ra]), np.array([x[1][1] for x in ra]),
                      np.array([x[2][0] for x in ra]), np.array([x[2][1] for x in ra]))
        _errorbar(a2, al, r, e, fmt="s-", label="chi(-)/Y(-)")
        have = True
    rb = [(al, c["Y_minus"], c["Y_plus"]) for al, c in rows if "Y_plus" in c and "Y_minus" in c]
    if rb:
        al = np.array([x[0] for x in rb])
        r, e = _ratio(np.array([x[1][0] for x in rb]), np.array([x[1][1] for x in rb]),
                      np.array([x[2][0] for x in rb]), np.array([x[2][1] for x in rb]))
        _errorbar(a2, al, r, e, fmt="o-", label="Y(-)/Y(+)")
        have = True
    a2.axhline(1.0, color="k", ls="--", lw=1, label="1")
    a2.plot([0, 1], [0, 1], "k:", lw=1, label=r"$\chi^{(-)}/\chi^{(+)}=\alpha$")
    a2.set_title("(b) ratios")
    _finish(a2, ylabel="ratio")
    if not have:
        a2.text(0.5, 0.5, "no data for the ratios", transform=a2.transAxes, ha="center")
    if excess:
        colors = _alpha_colors(excess)
        for p in excess:
            deltas = np.array([dl for _, dl in N_CONTACT])
            # The elastic n(delta) = n chi_E V_shell(delta): the file's reference of each n_contact.
            ideal = np.array([kr.reference(p, name) or np.nan for name, _ in N_CONTACT])
            m = np.array([kr.observable(p, name)[0] for name, _ in N_CONTACT])
            e = np.array([kr.observable(p, name)[1] for name, _ in N_CONTACT])
            _errorbar(a3, deltas, m / ideal, np.nan_to_num(e / ideal), fmt="o-", color=colors[p["name"]],
                      label=f"alpha={p['alpha']:g}")
        a3.set_xscale("log")
        a3.set_yscale("log")
        a3.axhline(1.0, color="k", ls="--", lw=1)
        a3.set_title("(c) cumulative excess n(delta) / elastic")
        _finish(a3, xlabel=r"$\delta/\sigma$", ylabel=r"$n(\delta)/(n\chi_E V_{shell}(\delta))$")
    fig.tight_layout()
    return FigureResult(k, f"Contact values Y, Y(+-), chi(-), {kr.group_label(key)}", cap, fig, notes=notes)


def fig_pressure(key, gp, tag):
    k = f"fig05_pressure_{tag}"
    phi, _, _, d = key
    cap = (f"Fig. 5 ({kr.group_label(key)}). Compressibility factor p/(nT) against alpha: measured from the "
           "collisional virial (eq. press, circles) and through B_22 (squares; p/(nT) = 1 + B_22 (Z_E - 1) "
           "T_E/T, from eq. B22 with the correction of docs/theory.md). Lines: molecular chaos, eq. "
           "pressmc, p/(nT) = 1 + 2^{d-2}(1 + alpha) chi phi with chi = chi_E (Enskog, solid), the static "
           "Y(-) (dashed) or the dynamic chi(-) (dotted).")
    a, m, e = vs_alpha(gp, "Z")
    if not a.size:
        return FigureResult(k, "Pressure", cap, skipped="no Z observable")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    _errorbar(ax, a, m, e, fmt="o", color="C0", label="MD, collisional virial")
    sel = [p for p in gp if "from_moments" in p["observables"].get("Z", {})]
    if sel:
        al = np.array([p["alpha"] for p in sel])
        z = np.array([p["observables"]["Z"]["from_moments"] for p in sel])
        ze = np.array([p["observables"]["Z"].get("from_moments_stderr", 0.0) for p in sel])
        _errorbar(ax, al, z, ze, fmt="s", mfc="none", color="C1", label="MD, through B_22")
    grid, z_enskog = _curve(d, phi, "Z")
    ax.plot(grid, z_enskog, "k-", lw=1.2, label="Enskog, chi = chi_E (eq. pressmc)")
    # eq. pressmc is linear in chi: Z_mc(chi) = 1 + (Z_E - 1) chi/chi_E, Z_E the file's reference.
    for name, ls, lab in (("Y_minus", "--", "mc, chi = Y(-)"), ("chi_minus", ":", "mc, chi = chi(-)")):
        rows = [(p["alpha"], c[0], kr.reference(p, "Z"), float(p["chi_E"])) for p in gp
                if (c := _contact_values(p).get(name)) is not None and kr.reference(p, "Z") is not None]
        if rows:
            a_, m_, ze_, chi_ = (np.array(x) for x in zip(*rows))
            ax.plot(a_, 1.0 + (ze_ - 1.0) * m_ / chi_, ls, color="k", lw=1, marker=".", label=lab)
    zmax = max(m.max() * 1.5, float(np.nanmax(z_enskog)) * 1.2)
    ax.set_ylim(min(1.0, m.min()) * 0.98, zmax)
    _finish(ax, ylabel=r"$p/(nT)$")
    fig.tight_layout()
    return FigureResult(k, f"Pressure, {kr.group_label(key)}", cap, fig)


def _B_panel(ax, gp, names, title, label_fmt):
    drawn = 0
    vmax = 0.0
    for i, n in enumerate(names):
        a, m, e = vs_alpha(gp, n)
        if a.size:
            _errorbar(ax, a, m, e, fmt="o-", color=COLORS[i % len(COLORS)], label=label_fmt(n))
            drawn += 1
            vmax = max(vmax, float(np.nanmax(m)))
    ax.axhline(1.0, color="k", ls="--", lw=1, label="Enskog: 1")
    if vmax > 20:
        ax.set_yscale("log")
    ax.set_title(title)
    return drawn


CUTOFF_MARKERS = {"0p1": "v", "0p03": "<", "0p01": ">", "0p003": "^"}
CUTOFF_SHIFT = 0.006  # alpha offset between the markers of consecutive cutoffs, so none hides another


def _heavy_tailed(ax, gp, name, color, label):
    """An average of 1/|v12.n| (B_n_0, chi_minus, ...): the plain mean, with its error bar only
    where the point's verdict says it is meaningful (open circles without one), and the cutoff
    scan NAME_cut0p1 ... NAME_cut0p003 as small markers of the same colour. Returns whether any
    point was drawn."""
    drawn = False
    for meaningful in (True, False):
        a, m, e = [], [], []
        for p in gp:
            o = p["observables"].get(name)
            if o is None or not np.isfinite(o["mean"]) or o.get("stderr_meaningful", True) != meaningful:
                continue
            a.append(p["alpha"])
            m.append(o["mean"])
            e.append(o["stderr"] if np.isfinite(o["stderr"]) else 0.0)
        if not a:
            continue
        if meaningful:
            _errorbar(ax, np.array(a), np.array(m), np.array(e), fmt="o", color=color, label=label)
        else:
            ax.plot(a, m, "o", mfc="none", color=color, ms=6, label=None if a_labelled(ax, label) else label)
        drawn = True
    for j, (cut, marker) in enumerate(CUTOFF_MARKERS.items()):
        a, m, e = vs_alpha(gp, f"{name}_cut{cut}")
        if a.size:
            _errorbar(ax, a + CUTOFF_SHIFT * (j + 1), m, e, fmt=marker, color=color, ms=3.5, alpha=0.7)
            drawn = True
    return drawn


def a_labelled(ax, label):
    return label in ax.get_legend_handles_labels()[1]


def _cutoff_legend(ax):
    """Legend entries for the open circles and the cutoff markers (grey)."""
    ax.plot([], [], "o", mfc="none", color="0.4", ms=6, ls="none", label="open: no error bar (verdict)")
    for cut, marker in CUTOFF_MARKERS.items():
        ax.plot([], [], marker, color="0.4", ms=3.5, ls="none", label=f"cut {cut.replace('p', '.')} v_E")


def _verdict_notes(gp, names):
    """The verdicts that say an error bar is not meaningful, one line per (point, status)."""
    out = []
    for p in gp:
        bad = sorted(n for n in names if not p["observables"].get(n, {}).get("stderr_meaningful", True))
        if bad:
            o = p["observables"][bad[0]]
            out.append(f"alpha = {p['alpha']:g}: {', '.join(bad)}: {o['status']} ({o.get('reason', '')})")
    return out


def fig_B_nn(key, gp, tag):
    k = f"fig06_B_nn_{tag}"
    cap = (f"Fig. 6 ({kr.group_label(key)}). Reduced moments B_nn = M_nn(T)/M^E_nn(T_E) (eqs. Mnm, a4, a6) "
           "for n = 0..4 against alpha; Enskog theory gives 1 (dashed). Exact checks: B_11 = omega/omega_E "
           "(crosses, eq. a5) and B_33 = 1 (eq. B33). B_00 = chi(-)/chi_E (eq. B00) averages 1/|v12.n|: the "
           "plain mean (circles; open, without error bar, where the verdict says the error bar is not "
           "meaningful) and its cutoff scan (triangles: 1/|v12.n| replaced by 2/x_c below x_c = 0.1, 0.03, "
           "0.01, 0.003 v_E).")
    names = [f"B_{n}_{n}" for n in range(1, 5)]
    if not kr.has_any(gp, names + ["B_0_0"]):
        return FigureResult(k, "B_nn", cap, skipped="no B_n_n observables")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    _B_panel(ax, gp, names, r"$B_{nn}$", lambda n: f"B_{n[2]}{n[4]}")
    if _heavy_tailed(ax, gp, "B_0_0", COLORS[len(names) % len(COLORS)], "B_00"):
        _cutoff_legend(ax)
        if max((p["observables"].get("B_0_0", {}).get("mean", 0.0) for p in gp), default=0.0) > 20:
            ax.set_yscale("log")
    a, m, _ = vs_alpha(gp, "omega_over_omegaE")
    if a.size:
        ax.plot(a, m, "kx", label=r"$\omega/\omega_E$")
    _finish(ax, ylabel=r"$B_{nn}$")
    fig.tight_layout()
    return FigureResult(k, f"Reduced moments B_nn, {kr.group_label(key)}", cap, fig,
                        notes=_verdict_notes(gp, ["B_0_0"]))


def fig_B_0m_n0(key, gp, tag):
    k = f"fig07_B_0m_B_n0_{tag}"
    cap = (f"Fig. 7 ({kr.group_label(key)}). Left: B_0m (m = 0..4), weights |cos theta|^m; right: B_n0 "
           "(n = 0..4), weights g^n (eqs. Mnm, a4, a6). Enskog theory: 1 (dashed). B_00 = chi(-)/chi_E "
           "(eq. B00, corrected) and every B_n0 average g^n/|v12.n|: the plain mean (circles; open, without "
           "error bar, where the verdict says the error bar is not meaningful) and its cutoff scan "
           "(triangles: 1/|v12.n| replaced by 2/x_c below x_c = 0.1, 0.03, 0.01, 0.003 v_E).")
    left = [f"B_0_{m}" for m in range(5)]
    right = [f"B_{n}_0" for n in range(5)]
    if not kr.has_any(gp, left + right):
        return FigureResult(k, "B_0m, B_n0", cap, skipped="no B_0_m / B_n_0 observables")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    _B_panel(a1, gp, left[1:], r"$B_{0m}$", lambda n: f"B_0{n[4]}")
    _heavy_tailed(a1, gp, "B_0_0", COLORS[4 % len(COLORS)], "B_00")
    if max((p["observables"].get("B_0_0", {}).get("mean", 0.0) for p in gp), default=0.0) > 20:
        a1.set_yscale("log")
    vmax = 0.0
    for i, n in enumerate(right):
        _heavy_tailed(a2, gp, n, COLORS[i % len(COLORS)], f"B_{n[2]}0")
        vmax = max([vmax] + [p["observables"][n]["mean"] for p in gp if n in p["observables"]])
    if kr.has_any(gp, [f"{n}_cut0p1" for n in right]):
        _cutoff_legend(a2)
    a2.axhline(1.0, color="k", ls="--", lw=1, label="Enskog: 1")
    if vmax > 20:
        a2.set_yscale("log")
    a2.set_title(r"$B_{n0}$")
    _finish(a1, ylabel=r"$B_{0m}$")
    _finish(a2, ylabel=r"$B_{n0}$")
    fig.tight_layout()
    notes = sorted({p["observables"][n]["note"] for p in gp for n in left
                    if n in p["observables"] and p["observables"][n]["note"]})
    notes += _verdict_notes(gp, right)
    return FigureResult(k, f"Reduced moments B_0m and B_n0, {kr.group_label(key)}", cap, fig, notes=notes)


def fig_collisional(key, gp, tag):
    k = f"fig08_collisional_averages_{tag}"
    d = key[3]
    cap = (f"Fig. 8 ({kr.group_label(key)}). Collisional averages (eq. collav) against alpha, symbols MD. "
           "Solid lines: molecular chaos with a2 from eq. a2 (eq. averages, general d; <g*^2> with the "
           "corrected factor 2; <cos psi12> = -0.2334 and <psi12> = 107.13 deg in 2D by quadrature; <b> = "
           "(d-1)/d and <sqrt(1-b^2)> = pi/4 (2D) from eq. b33; <c1.c2/g> = <c1.c2/|g cos theta|> = 0). "
           "Dashed lines: the same averages from the measured reduced moments, eq. a24 (a16, a18: b_31/b_11) "
           "and eqs. a19, a20 (a20 corrected: B_20/B_00).")
    panels = [
        ("(a)", [("c1sq_coll", "<c1^2>"), ("c1c2_coll", "<c1.c2>"), ("cos_psi12_coll", "<cos psi12>"),
                 ("b_coll", "<b>"), ("sqrt1mb2_coll", "<sqrt(1-b^2)>")]),
        ("(b)", [("g2_coll", "<g^2>"), ("G2_coll", "<G^2>"), ("gstar2_coll", "<g*^2>"),
                 ("c1starc2star_coll", "<c1*.c2*>")]),
        ("(c)", [("psi12_deg_coll", "<psi12> (deg)")]),
        ("(d)", [("c1c2_over_g_coll", "<c1.c2/g>"), ("c1c2_over_gcos_coll", "<c1.c2/|g cos|>")]),
    ]
    all_names = [n for _, lst in panels for n, _ in lst]
    if not kr.has_any(gp, all_names):
        return FigureResult(k, "Collisional averages", cap, skipped="no collisional averages (*_coll)")
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    theory = {n: _curve(d, key[0], n) for n in all_names}
    fromB = {n: s for n in all_names if (s := _from_moments(gp, n))[0].size}
    for ax, (title, lst) in zip(axes.ravel(), panels):
        drawn = False
        for i, (n, lab) in enumerate(lst):
            c = COLORS[i % len(COLORS)]
            a, m, e = vs_alpha(gp, n)
            if a.size:
                _errorbar(ax, a, m, e, fmt="o", color=c, label=lab)
                drawn = True
            ax.plot(*theory[n], "-", color=c, lw=1)
            if n in fromB:
                ax.plot(fromB[n][0], fromB[n][1], "--", color=c, lw=1, label=lab + " from B (eqs. a16-a20)")
        if not drawn:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center")
        ax.set_title(title)
        _finish(ax)
    fig.tight_layout()
    return FigureResult(k, f"Collisional averages, {kr.group_label(key)}", cap, fig)


def _from_moments(gp, name):
    """(alpha, value): kickgas's prediction of `name` from each point's measured B_nm (attribute
    from_moments: eqs. a16-a23, B22), over the points that have one."""
    rows = [(p["alpha"], p["observables"][name]["from_moments"]) for p in gp
            if "from_moments" in p["observables"].get(name, {})]
    return (np.array([r[0] for r in rows]), np.array([r[1] for r in rows]))


def fig_c1c2_r(key, gp, tag):
    k = f"fig09_c1c2_r_{tag}"
    cap = (f"Fig. 9 ({kr.group_label(key)}). Static velocity correlation <c1.c2>(r) (eq. a21) against r/sigma "
           "for each alpha; left linear, right logarithmic (positive values). Molecular chaos: 0. Error "
           "bars: standard error of the mean in each bin (from the stored sums of squares) when available.")
    sel = [p for p in gp if "c1c2_r" in p["profiles"]]
    if not sel:
        why = "no c1c2_r profile"
        if any("c1c2_r" in p["histograms"] for p in gp):
            why = "c1c2_r has only counts (needs a mean or sum dataset)"
        return FigureResult(k, "<c1.c2>(r)", cap, skipped=why)
    colors = _alpha_colors(sel)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for p in sel:
        pr = p["profiles"]["c1c2_r"]
        c = colors[p["name"]]
        r, v, e = _profile_xy(pr)
        a1.errorbar(r, v, yerr=e, fmt="-", lw=1, color=c, label=f"alpha={p['alpha']:g}")
        pos = v > 0
        a2.semilogy(r[pos], v[pos], "-", lw=1, color=c)
    a1.axhline(0.0, color="k", ls="--", lw=1, label="molecular chaos: 0")
    _finish(a1, xlabel=r"$r/\sigma$", ylabel=r"$\langle c_1\cdot c_2\rangle(r)$")
    _finish(a2, xlabel=r"$r/\sigma$", legend=False)
    fig.tight_layout()
    return FigureResult(k, f"<c1.c2>(r), {kr.group_label(key)}", cap, fig)


def fig_c1c2_contact(key, gp, tag):
    k = f"fig10_c1c2_contact_{tag}"
    d = key[3]
    cap = (f"Fig. 10 ({kr.group_label(key)}). Velocity correlation at contact: the static <c1.c2>(r -> sigma) "
           "(circles; extrapolated from <c1.c2>(r) when the file has no c1c2_contact), and the dynamic "
           "<c1.c2>_dyn and its precollision part <c1.c2>(-)_dyn (measured: triangles; from the measured "
           "B_nm through eqs. a22 and a23: solid and dashed lines). Enskog theory (B = 1, T = T_E): "
           "<c1.c2>_dyn = (1 - alpha)/4 (thin dotted), <c1.c2>(-)_dyn = 0 = static value.")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    drawn = False
    a, m, e = vs_alpha(gp, "c1c2_contact")
    notes = []
    if not a.size:
        rows = []
        for p in gp:
            if "c1c2_r" in p["profiles"]:
                val, err = kr.extrapolate_to_contact(p["profiles"]["c1c2_r"])
                if np.isfinite(val):
                    rows.append((p["alpha"], val, err))
        if rows:
            a, m, e = (np.array(x) for x in zip(*rows))
            notes.append("static contact value extrapolated from <c1.c2>(r)")
    if a.size:
        _errorbar(ax, a, m, e, fmt="o", color="C0", label="static <c1.c2>(r->sigma)")
        drawn = True
    for n, mk, c, lab in (("c1c2_dyn", "^", "C1", "<c1.c2>_dyn"), ("c1c2_dyn_minus", "v", "C2", "<c1.c2>(-)_dyn")):
        a, m, e = vs_alpha(gp, n)
        if a.size:
            _errorbar(ax, a, m, e, fmt=mk, color=c, label=lab + " (measured)")
            drawn = True
    for n, ls, c, lab in (("c1c2_dyn", "-", "C1", "eq. a22 from B"), ("c1c2_dyn_minus", "--", "C2", "eq. a23 from B")):
        al, pred = _from_moments(gp, n)
        if al.size:
            ax.plot(al, pred, ls, color=c, label=lab)
            drawn = True
    if not drawn:
        plt.close(fig)
        return FigureResult(k, "<c1.c2> at contact", cap,
                            skipped="no c1c2_contact, c1c2_dyn, c1c2_dyn_minus, c1c2_r or B_0_0/B_2_0/B_2_2")
    ax.plot(*_curve(d, key[0], "c1c2_dyn"), ":", color="k", lw=1, label="Enskog <c1.c2>_dyn = (1-alpha)/4")
    ax.axhline(0.0, color="k", lw=0.5)
    _finish(ax, ylabel="velocity correlation at contact")
    fig.tight_layout()
    return FigureResult(k, f"<c1.c2> at contact, {kr.group_label(key)}", cap, fig, notes=notes)


def _theory_line(dist, h, values):
    """The part of a `kickgas theory` curve inside the histogram's range."""
    x = np.asarray(dist["x"], float)
    inside = (x >= h.edges[0]) & (x <= h.edges[-1])
    return x[inside], np.asarray(values, float)[inside]


def _distribution_figure(key, gp, tag, k, hist, title, cap, xlabel, logy=False, per_alpha=False):
    """Histogram `hist` of each point with kickgas's theory density: black the Maxwellian (or the
    f-independent) curve, thin coloured lines the Sonine curve at each alpha when per_alpha."""
    sel = [p for p in gp if _hist(p, hist)]
    if not sel:
        return FigureResult(k, title, cap, skipped=f"no {hist} histogram")
    dist = _distributions(key[3], key[0], [p["alpha"] for p in sel])[hist]
    alphas = sorted(p["alpha"] for p in sel)
    colors = _alpha_colors(sel)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for p in sel:
        h = p["histograms"][hist]
        _hist_plot(ax, h, colors[p["name"]], f"alpha={p['alpha']:g}")
        if per_alpha:
            ax.plot(*_theory_line(dist, h, dist["sonine"][alphas.index(p["alpha"])]), "-", color=colors[p["name"]],
                    lw=0.7, alpha=0.7)
    ax.plot(*_theory_line(dist, sel[0]["histograms"][hist], dist["maxwellian"]), "k-", lw=1.3,
            label="molecular chaos")
    if logy:
        ax.set_yscale("log")
    _finish(ax, xlabel=xlabel, ylabel="probability density")
    fig.tight_layout()
    return FigureResult(k, title + f", {kr.group_label(key)}", cap, fig)


def fig_P_b(key, gp, tag):
    cap = (f"Fig. 11 ({kr.group_label(key)}). Distribution of the impact parameter b = sin theta of colliding "
           "pairs for each alpha; molecular chaos gives P(b) = (d-1) b^{d-2} (eq. b33), uniform in 2D "
           "(eq. b3), for any f. Densities are counts / (total x bin width); error bars Poisson.")
    return _distribution_figure(key, gp, tag, f"fig11_P_b_{tag}", "P_b", "P(b)", cap, "b")


def fig_P_cos_psi12(key, gp, tag):
    cap = (f"Fig. 12 ({kr.group_label(key)}). Distribution of cos psi12 = c1.c2/(c1 c2) at collision for each "
           "alpha; the black line is molecular chaos with a Maxwellian f (P_psi12 by quadrature, "
           "docs/theory.md; divergent but integrable at +-1 in 2D).")
    return _distribution_figure(key, gp, tag, f"fig12_P_cos_psi12_{tag}", "P_cos_psi12", "P(cos psi12)", cap,
                                r"$\cos\psi_{12}$")


def fig_P_c1c2(key, gp, tag):
    cap = (f"Fig. 13 ({kr.group_label(key)}). Distribution of c1.c2 for colliding pairs; the black line is "
           "molecular chaos with a Maxwellian f (closed form from the independence of g and G, "
           "docs/theory.md). Logarithmic axis to show the tails.")
    return _distribution_figure(key, gp, tag, f"fig13_P_c1c2_{tag}", "P_c1c2", "P(c1.c2)", cap,
                                r"$c_1\cdot c_2$", logy=True)


def fig_P_g_G(key, gp, tag):
    k = f"extra_P_g_P_G_{tag}"
    d = key[3]
    cap = (f"Relative speed P_r(g) (left, eq. b1) and centre-of-mass speed P_CM(G) (right, eq. b2) of "
           f"colliding pairs ({kr.group_label(key)}); thin lines: molecular chaos with the Sonine f, a2 from "
           "eq. a2 at each alpha (first order; general-d forms of docs/theory.md).")
    sel = [p for p in gp if _hist(p, "P_g") or _hist(p, "P_G")]
    if not sel:
        return FigureResult(k, "P_r(g), P_CM(G)", cap, skipped="no P_g / P_G histograms")
    colors = _alpha_colors(sel)
    alphas = sorted(p["alpha"] for p in sel)
    dists = _distributions(d, key[0], alphas)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, hist, xl in ((axes[0], "P_g", "g"), (axes[1], "P_G", "G")):
        for p in sel:
            h = _hist(p, hist)
            if h is not None:
                c = colors[p["name"]]
                _hist_plot(ax, h, c, f"alpha={p['alpha']:g}")
                ax.plot(*_theory_line(dists[hist], h, dists[hist]["sonine"][alphas.index(p["alpha"])]), "-",
                        color=c, lw=0.8)
        _finish(ax, xlabel=xl, ylabel="probability density")
    fig.tight_layout()
    return FigureResult(k, f"P_r(g) and P_CM(G), {kr.group_label(key)}", cap, fig)


def fig_speed_distribution(key, gp, tag):
    k = f"extra_speed_distribution_{tag}"
    cap = (f"Unconstrained speed distribution of all particles ({kr.group_label(key)}), logarithmic axis out "
           "to the tail: black, Maxwellian; thin coloured lines, the first Sonine correction "
           "Omega_d c^{d-1} phi(c)[1 + a2 S2(c^2)] with a2 from eq. a2 (eq. expansion). The paper predicts an "
           "overpopulated tail exp(-C c^{3/2}).")
    return _distribution_figure(key, gp, tag, k, "f_c", "Speed distribution", cap, "c", logy=True, per_alpha=True)


def fig_P_c_collapse(key, gp, tag):
    k = f"fig16_P_c_collapse_{tag}"
    d = key[3]
    tel = float(kr.theory_curves(d, key[0], curves=("references",))["constants"]["c1sq_coll_maxwellian"])
    cap = (f"Fig. 16 ({kr.group_label(key)}). (a) Speed distribution P(c) of the colliding particles for each "
           "alpha; black: molecular chaos, eq. Pc_1 (Maxwellian). (b) Collapse: sqrt(T(alpha)) P(c) "
           "against c/sqrt(T(alpha)), with T(alpha) = <c1^2>_coll the mean energy of a particle at "
           "collision (observable c1sq_coll, else the second moment of the histogram); the black "
           f"line is eq. Pc_1 drawn the same way with its own T = <c1^2>_coll = {tel:g} (elastic value).")
    sel = [p for p in gp if _hist(p, "P_v")]
    if not sel:
        return FigureResult(k, "P(c) of colliding particles", cap, skipped="no P_v histogram")
    colors = _alpha_colors(sel)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    notes = []
    for p in sel:
        h = p["histograms"]["P_v"]
        c = colors[p["name"]]
        _hist_plot(a1, h, c, f"alpha={p['alpha']:g}")
        o = kr.observable(p, "c1sq_coll")
        T = o[0] if o is not None else h.moment(2)
        if o is None:
            notes.append(f"alpha={p['alpha']:g}: T(alpha) from the histogram's second moment")
        s = math.sqrt(T)
        _hist_plot(a2, h, c, f"alpha={p['alpha']:g}, T={T:.3f}", scale_x=1.0 / s, scale_y=s)
    dist = _distributions(d, key[0], [p["alpha"] for p in sel])["P_v"]
    x, pv = _theory_line(dist, sel[0]["histograms"]["P_v"], dist["maxwellian"])
    a1.plot(x, pv, "k-", lw=1.3, label="eq. Pc_1")
    st = math.sqrt(tel)
    a2.plot(x / st, st * pv, "k-", lw=1.3, label="eq. Pc_1 (elastic)")
    a1.set_title("(a)")
    a2.set_title("(b) collapse")
    _finish(a1, xlabel="c", ylabel="P(c)")
    _finish(a2, xlabel=r"$c/\sqrt{T(\alpha)}$", ylabel=r"$\sqrt{T(\alpha)}\,P(c)$")
    fig.tight_layout()
    return FigureResult(k, f"P(c) of colliding particles and its collapse, {kr.group_label(key)}", cap, fig,
                        notes=notes)


def recollision_rows(gp):
    rows = []
    for p in gp:
        r0, r1 = kr.observable(p, "R0"), kr.observable(p, "R1")
        if r0 is not None or r1 is not None:
            rows.append((p["alpha"], r0, r1))
    return rows


def fig_recollisions(key, gp, tag):
    k = f"tab1_recollisions_{tag}"
    cap = (f"Table 1 ({kr.group_label(key)}). Recollision fractions against alpha: R0, the pair collided last "
           "with each other and with nobody in between (noise-induced), and R1, the pair recollides after "
           "exactly one collision of one of them with a third particle (definitions in "
           "docs/observables.md). Open symbols: the paper's table (MD, phi = 0.2, N = 5000). No kinetic "
           "theory exists (molecular chaos has no recollisions); the table itself is in the report and "
           "in recollisions_<scan>.tsv.")
    rows = recollision_rows(gp)
    if not rows:
        return FigureResult(k, "Recollisions", cap, skipped="no R0 / R1 observables")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for idx, (lab, c) in enumerate((("R0 (noise-induced)", "C0"), ("R1 (third particle)", "C1"))):
        pts = [(row[0], row[idx + 1]) for row in rows if row[idx + 1] is not None]
        if pts:
            al = np.array([x[0] for x in pts])
            m = np.array([x[1][0] for x in pts]) * 100.0
            e = np.nan_to_num(np.array([x[1][1] for x in pts]) * 100.0)
            _errorbar(ax, al, m, e, fmt="o-", color=c, label=lab + ", MD (this file)")
        pa = np.array(sorted(kr.PAPER_RECOLLISIONS))
        ax.plot(pa, [kr.PAPER_RECOLLISIONS[a][idx] for a in pa], "s", mfc="none", color=c,
                label=lab.split(" ")[0] + ", paper (phi=0.2)")
    _finish(ax, ylabel="fraction of collisions (%)")
    fig.tight_layout()
    return FigureResult(k, f"Recollisions, {kr.group_label(key)}", cap, fig)


def write_recollision_table(gp, path):
    rows = recollision_rows(gp)
    with open(path, "w") as f:
        f.write("alpha\tR0_percent\tR0_stderr\tR1_percent\tR1_stderr\n")
        for a, r0, r1 in rows:
            cells = [f"{a:g}"]
            for r in (r0, r1):
                cells += ([f"{100 * r[0]:.4g}", f"{100 * r[1]:.2g}"] if r is not None else ["", ""])
            f.write("\t".join(cells) + "\n")


# ---- Snapshots ---------------------------------------------------------------------------

def _frames(snap):
    x, y = np.atleast_2d(snap["x"]), np.atleast_2d(snap["y"])
    vx = np.atleast_2d(snap["vx"]) if "vx" in snap else None
    vy = np.atleast_2d(snap["vy"]) if "vy" in snap else None
    return x, y, vx, vy


def _disks(ax, x, y, L, values=None, cmap="coolwarm", vmin=None, vmax=None, color="k"):
    """Disks of diameter sigma at real scale, positions in units of the box length."""
    offsets = np.column_stack([np.mod(x, L) / L, np.mod(y, L) / L])
    w = np.full(offsets.shape[0], 1.0 / L)
    coll = EllipseCollection(w, w, np.zeros_like(w), units="xy", offsets=offsets,
                             offset_transform=ax.transData, cmap=cmap if values is not None else None)
    if values is not None:
        coll.set_array(values)
        coll.set_clim(vmin, vmax)
    else:
        coll.set_facecolor(color)
    ax.add_collection(coll)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    return coll


def _snapshot_points(points):
    sel = [p for p in points if p.get("snapshot")]
    return sorted(sel, key=lambda p: (p["alpha"], p["phi"]))[:MAX_SNAPSHOT_POINTS], len(sel)


def _point_tag(p):
    return f"alpha{p['alpha']:g}_phi{p['phi']:g}"


def fig_snapshots(res):
    """Fig. 14: several snapshots of one point: the final states of up to four replicas (kickgas's
    "snapshot" observable keeps the final production state of each replica)."""
    sel, total = _snapshot_points(res["points"])
    multi = [p for p in sel if np.atleast_2d(p["snapshot"]["x"]).shape[0] > 1]
    cap = ("Fig. 14. Snapshots of the whole box, disks at real scale, lengths in units of the box length. "
           "The paper shows four consecutive frames 50 collisions per particle apart; here the final "
           "states of up to four independent replicas.")
    if not multi:
        return [FigureResult("fig14_snapshots", "Snapshots", cap,
                             skipped="no point with snapshots of several replicas")]
    out = []
    for p in multi:
        snap = p["snapshot"]
        x, y, _, _ = _frames(snap)
        L = float(p.get("box_length", 1.0))
        nf = min(4, x.shape[0])
        fig, axes = plt.subplots(1, nf, figsize=(3.2 * nf, 3.4))
        axes = np.atleast_1d(axes)
        times = snap.get("time")
        for i, ax in enumerate(axes):
            _disks(ax, x[i], y[i], L)
            t = f", t={np.atleast_1d(times)[i]:.4g}" if times is not None and np.size(times) > i else ""
            ax.set_title(f"replica {i}{t}", fontsize=9)
            ax.tick_params(labelsize=7)
        fig.suptitle(f"alpha={p['alpha']:g}, phi={p['phi']:g}, N={p.get('N')}: final states of independent "
                     "replicas", fontsize=10)
        fig.tight_layout()
        out.append(FigureResult(f"fig14_snapshots_{_point_tag(p)}", f"Snapshots, alpha={p['alpha']:g}, "
                                f"phi={p['phi']:g}", cap, fig))
    return out


def fig_cold_hot(res):
    """Fig. 15: particles below / above the median kinetic energy, coloured by kinetic energy."""
    sel, total = _snapshot_points(res["points"])
    cap = ("Fig. 15. Snapshot (the last stored frame, or the last replica's final state) split at the "
           "median kinetic energy E*: left the colder "
           "half, right the hotter half, disks at real scale coloured by kinetic energy v^2/2 (m = 1; "
           "colour scale shared), lengths in units of the box length. Cold dense regions show as clusters "
           "on the left at small alpha.")
    if not sel:
        return [FigureResult("fig15_cold_hot", "Cold and hot halves", cap, skipped="no snapshot")]
    out = []
    for p in sel:
        x, y, vx, vy = _frames(p["snapshot"])
        if vx is None or vy is None:
            out.append(FigureResult(f"fig15_cold_hot_{_point_tag(p)}", "Cold and hot halves", cap,
                                    skipped="snapshot without velocities"))
            continue
        L = float(p.get("box_length", 1.0))
        e = 0.5 * (vx[-1] ** 2 + vy[-1] ** 2)
        if "vz" in p["snapshot"]:
            e = e + 0.5 * np.atleast_2d(p["snapshot"]["vz"])[-1] ** 2
        med = np.median(e)
        cold = e <= med
        vmin, vmax = np.percentile(e, 1), np.percentile(e, 99)
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.6), layout="constrained")
        coll = None
        for ax, mask, lab in ((axes[0], cold, "E < E* (cold half)"), (axes[1], ~cold, "E > E* (hot half)")):
            coll = _disks(ax, x[-1][mask], y[-1][mask], L, values=e[mask], vmin=vmin, vmax=vmax)
            ax.set_title(f"{lab}: {mask.sum()} particles", fontsize=9)
        fig.colorbar(coll, ax=list(axes), shrink=0.8, label="kinetic energy")
        fig.suptitle(f"alpha={p['alpha']:g}, phi={p['phi']:g}, N={p.get('N')}, E*={med:.3g}", fontsize=10)
        out.append(FigureResult(f"fig15_cold_hot_{_point_tag(p)}",
                                f"Cold and hot halves, alpha={p['alpha']:g}, phi={p['phi']:g}", cap, fig))
    if total > len(sel):
        out[-1].notes.append(f"{total - len(sel)} more points have snapshots; only the {len(sel)} smallest alphas "
                             "are drawn (figures.MAX_SNAPSHOT_POINTS)")
    return out


# ---- Driver ------------------------------------------------------------------------------

PER_SCAN = [fig_g_r, fig_contact, fig_pressure, fig_B_nn, fig_B_0m_n0, fig_collisional, fig_c1c2_r,
            fig_c1c2_contact, fig_P_b, fig_P_cos_psi12, fig_P_c1c2, fig_P_c_collapse, fig_recollisions,
            fig_P_g_G, fig_speed_distribution]


def build_figures(res):
    """Yields FigureResult for every figure, in paper order (drawn or skipped)."""
    yield fig_temperature_omega(res)
    yield fig_a2(res)
    groups = kr.scan_groups(res["points"])
    keys = list(groups)
    for f in PER_SCAN:
        if f is fig_P_c_collapse:
            yield from fig_snapshots(res)
            yield from fig_cold_hot(res)
        for key, gp in groups.items():
            yield f(key, gp, _tag(key, keys))
    yield fig_energy_balance(res)


def _collapse_skips(records):
    """One skip line per figure kind rather than one per scan."""
    out, seen = [], {}
    for r in records:
        if r.skipped is None:
            continue
        kind = r.key.split("_phi")[0]
        if kind in seen:
            continue
        seen[kind] = r
        out.append(r)
    return out


def save_figures(res, outdir, dpi=110, only=None):
    """Draws and saves every figure as PNG in outdir; returns the FigureResult list (figures closed)."""
    os.makedirs(outdir, exist_ok=True)
    records = []
    for r in build_figures(res):
        if only and not any(r.key.startswith(o) for o in only):
            if r.fig is not None:
                plt.close(r.fig)
            continue
        if r.fig is not None:
            r.path = os.path.join(outdir, r.key + ".png")
            r.fig.savefig(r.path, dpi=dpi)
            plt.close(r.fig)
            r.fig = None
        records.append(r)
    groups = kr.scan_groups(res["points"])
    for key, gp in groups.items():
        if recollision_rows(gp):
            write_recollision_table(gp, os.path.join(outdir, f"recollisions_{_tag(key, list(groups))}.tsv"))
    return records


def main(argv=None):
    ap = argparse.ArgumentParser(description="Draw the paper's figures from a kickgas result file.")
    ap.add_argument("result", help="RESULT.h5 written by kickgas run --output (or kickgas merge)")
    ap.add_argument("--out", required=True, help="directory for the PNG files (created)")
    ap.add_argument("--dpi", type=int, default=110)
    ap.add_argument("--only", default="", help="comma-separated figure-name prefixes, e.g. fig01,fig11")
    a = ap.parse_args(argv)
    if a.dpi <= 0:
        ap.error(f"--dpi {a.dpi}: must be a positive number of dots per inch")
    res = kr.read_result_or_exit(ap, a.result)
    kr.require_theory_or_exit(ap)
    only = [s for s in a.only.split(",") if s]
    records = save_figures(res, a.out, dpi=a.dpi, only=only)
    if only and not records:
        names = sorted({r.key.split("_")[0] for r in build_figures(res)})
        ap.error(f"--only {a.only}: matches no figure of this file (its figures: {', '.join(names)})")
    drawn = [r for r in records if r.path]
    for r in drawn:
        print(f"wrote {r.path}")
    for r in _collapse_skips(records):
        print(f"skipped {r.key.split('_phi')[0]}: {r.skipped}")
    for p in res["points"]:
        for prob in p["problems"]:
            print(f"note: {p['name']}: {prob}")
    print(f"{len(drawn)} figures in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
