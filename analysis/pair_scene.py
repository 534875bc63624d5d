#!/usr/bin/python3
"""Figures and tables of the two-particle scene (docs/pair-scene.md).

    analysis/pair_scene.py --scene PAIR.h5 [PAIR2.h5 ...] [--bulk BULK.json ...] --out DIR

Writes into DIR:
  pair_R0_vs_bulk.png, pair_R0_vs_bulk.tsv   the scene's R0 against the bulk's (kickgas run with
                                             --observables recollisions) at the same (alpha, phi, K)
  pair_Pn.png                                P(n) per alpha and K
  pair_alpha_eff.png                         alpha_eff and <n> against alpha, one curve per (phi, K)
  pair_alpha_eff_table.png                   alpha_eff against the incoming |g_n| per b bin
  pair_kernel.png                            the effective kernel P(g_out | g_in, b) for three incoming cells
  pair_boltzmann.png, pair_boltzmann.tsv     the effective Boltzmann term's T/T_E and omega/omega_E
                                             against the bulk's
  pair_report.html                           the figures (embedded) and the tables, self-contained
A point of the scene is matched with a bulk point of the same alpha, phi, K and dim.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kickgas_results as kr  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

GN_BINS, B_BINS, GN_MAX = 8, 5, 4.0  # PairTableBins


def obs(p, name):
    v = kr.observable(p, name)
    return v if v is not None else (math.nan, math.nan)


def key(p):
    return (round(p["alpha"], 6), round(p["phi"], 6), round(p["K"], 6), p.get("dim", 2))


def effective_boltzmann(p):
    """Enskog with the scene's collision sequence in place of one collision (docs/pair-scene.md):
    T/T_E = ((1 - alpha^2) / eps)^(2/3), eps = <Delta E> / <g_n^2 / 4>; omega/omega_E = <n> sqrt(T/T_E)."""
    eps, eps_se = obs(p, "pair_inelasticity_eff")
    n, n_se = obs(p, "pair_collisions")
    a = p["alpha"]
    if not (eps > 0) or a >= 1:
        return (math.nan,) * 4
    t = ((1 - a * a) / eps) ** (2.0 / 3.0)
    t_se = t * (2.0 / 3.0) * eps_se / eps
    w = n * math.sqrt(t)
    w_se = w * math.hypot(n_se / n, 0.5 * t_se / t)
    return t, t_se, w, w_se


def load_bulk(paths):
    bulk = {}
    for path in paths:
        with open(path) as f:
            for p in json.load(f)["points"]:
                k = (round(p["alpha"], 6), round(p["phi"], 6), round(p["K"], 6), p.get("dim", 2))
                bulk[k] = p["observables"]
    return bulk


def bulk_value(b, name):
    o = b.get(name)
    if o is None or o["mean"] is None:
        return math.nan, math.nan
    return o["mean"], (o["stderr"] if o["stderr"] is not None else math.nan)


def fmt(v, e):
    return f"{v:.5g} +- {e:.2g}" if np.isfinite(v) else "-"


def r0_comparison(points, bulk, out):
    rows = []
    for p in points:
        b = bulk.get(key(p))
        if b is None:
            continue
        rows.append((p, obs(p, "R0"), bulk_value(b, "R0"), bulk_value(b, "omega_over_omegaE")))
    if not rows:
        return
    with open(os.path.join(out, "pair_R0_vs_bulk.tsv"), "w") as f:
        f.write("alpha\tphi\tK\tguard_rate\tR0_scene\tR0_scene_se\tR0_bulk\tR0_bulk_se\tomega_over_omegaE_bulk\n")
        for p, s, b, w in rows:
            rate = p.get("interruption_rate", "")
            f.write(f"{p['alpha']:g}\t{p['phi']:g}\t{p['K']:g}\t{rate}\t{s[0]:.6g}\t{s[1]:.3g}\t{b[0]:.6g}\t{b[1]:.3g}\t{w[0]:.5g}\n")
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for (phi, K), marker in zip(sorted({(p["phi"], p["K"]) for p, *_ in rows}), "osD^v<>"):
        sel = [r for r in rows if (r[0]["phi"], r[0]["K"]) == (phi, K)]
        ax.errorbar([r[2][0] for r in sel], [r[1][0] for r in sel], xerr=[r[2][1] for r in sel],
                    yerr=[r[1][1] for r in sel], fmt=marker, label=f"phi={phi:g}, K={K:g}")
        for r in sel:
            ax.annotate(f"{r[0]['alpha']:g}", (r[2][0], r[1][0]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    lim = max(max(r[1][0] for r in rows), max(r[2][0] for r in rows)) * 1.15
    lo = min(min(r[1][0] for r in rows), min(r[2][0] for r in rows)) / 1.5
    ax.plot([lo, lim], [lo, lim], "k:", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("bulk R0 (kickgas run)")
    ax.set_ylabel("scene R0 = <n-1>/<n> (kickgas pair)")
    ax.set_title("Noise-induced recollisions: scene against bulk (labels: alpha)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pair_R0_vs_bulk.png"), dpi=110)
    plt.close(fig)


def boltzmann_comparison(points, bulk, out):
    rows = []
    for p in points:
        b = bulk.get(key(p))
        if b is None or p["alpha"] >= 1:
            continue
        rows.append((p, effective_boltzmann(p), bulk_value(b, "T_over_TE"), bulk_value(b, "omega_over_omegaE")))
    if not rows:
        return
    with open(os.path.join(out, "pair_boltzmann.tsv"), "w") as f:
        f.write("alpha\tphi\tK\tT_pred\tT_pred_se\tT_bulk\tT_bulk_se\tomega_pred\tomega_pred_se\tomega_bulk\tomega_bulk_se\n")
        for p, e, t, w in rows:
            f.write(f"{p['alpha']:g}\t{p['phi']:g}\t{p['K']:g}\t{e[0]:.5g}\t{e[1]:.2g}\t{t[0]:.5g}\t{t[1]:.2g}"
                    f"\t{e[2]:.5g}\t{e[3]:.2g}\t{w[0]:.5g}\t{w[1]:.2g}\n")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, (i, j, label) in zip(axes, ((0, 2, "T/T_E"), (2, 3, "omega/omega_E"))):
        for (phi, K), marker in zip(sorted({(r[0]["phi"], r[0]["K"]) for r in rows}), "osD^v<>"):
            sel = [r for r in rows if (r[0]["phi"], r[0]["K"]) == (phi, K)]
            bulk_idx = 2 if i == 0 else 3
            ax.errorbar([r[bulk_idx][0] for r in sel], [r[1][i] for r in sel], xerr=[r[bulk_idx][1] for r in sel],
                        yerr=[r[1][i + 1] for r in sel], fmt=marker, label=f"phi={phi:g}, K={K:g}")
            for r in sel:
                ax.annotate(f"{r[0]['alpha']:g}", (r[bulk_idx][0], r[1][i]), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        vals = [r[1][i] for r in rows] + [r[2 if i == 0 else 3][0] for r in rows]
        lo, hi = min(vals) * 0.97, max(vals) * 1.03
        ax.plot([lo, hi], [lo, hi], "k:", lw=0.8)
        ax.set_xlabel(f"bulk {label}")
        ax.set_ylabel(f"effective Boltzmann {label}")
        ax.legend(fontsize=8)
    fig.suptitle("Enskog with the scene's effective collision (labels: alpha)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pair_boltzmann.png"), dpi=110)
    plt.close(fig)


def pn_figure(points, out):
    pts = [p for p in points if "pair_n" in p["histograms"] and round(p["alpha"], 6) in (0.0, 0.3, 0.6)]
    if not pts:
        return
    Ks = sorted({p["K"] for p in pts})
    if len(Ks) > 4:  # the decades
        Ks = [k for k in Ks if math.log10(k) == round(math.log10(k))] or Ks[:4]
    fig, axes = plt.subplots(1, len(Ks), figsize=(4.2 * len(Ks), 3.8), squeeze=False)
    for ax, K in zip(axes[0], Ks):
        for p in sorted((p for p in pts if p["K"] == K), key=lambda p: (p["phi"], p["alpha"])):
            h = p["histograms"]["pair_n"]
            prob = h.counts / h.total
            ok = prob > 0
            ax.semilogy(h.centers[ok], prob[ok], "o-", ms=3, label=f"alpha={p['alpha']:g}, phi={p['phi']:g}")
        ax.set_xlim(0.5, 12.5)
        ax.set_xlabel("n (collisions of the pair per trial)")
        ax.set_ylabel("P(n)")
        ax.set_title(f"K = {K:g}")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pair_Pn.png"), dpi=110)
    plt.close(fig)


def alpha_eff_figure(points, out):
    groups = {}
    for p in points:
        groups.setdefault((p["phi"], p["K"], p.get("guard", "")), []).append(p)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for (phi, K, _), pts in sorted(groups.items()):
        pts.sort(key=lambda p: p["alpha"])
        a = [p["alpha"] for p in pts]
        for ax, name in zip(axes, ("pair_alpha_eff", "pair_inelasticity_eff", "R0")):
            v = [obs(p, name) for p in pts]
            if name == "pair_alpha_eff":
                v = [(x[0] - p["alpha"], x[1]) for x, p in zip(v, pts)]
            ax.errorbar(a, [x[0] for x in v], yerr=[x[1] for x in v], fmt="o-", ms=3, label=f"phi={phi:g}, K={K:g}")
    axes[0].axhline(0, color="k", ls=":", lw=0.8)
    axes[0].set_ylabel("alpha_eff - alpha (alpha_eff = -g_out.n0 / g_in.n0)")
    axes[1].plot(np.linspace(0, 1, 50), 1 - np.linspace(0, 1, 50) ** 2, "k:", lw=0.8)
    axes[1].set_ylabel("eps = <Delta E> / <g_n^2/4> (dotted: 1 - alpha^2)")
    axes[2].set_ylabel("R0 = <n-1>/<n>")
    axes[2].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("alpha")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pair_alpha_eff.png"), dpi=110)
    plt.close(fig)


def alpha_eff_table_figure(points, out):
    pts = [p for p in points if "pair_alpha_eff_table" in p["arrays"]]
    if not pts:
        return
    # The most recollision-rich point shows the structure best.
    p = max(pts, key=lambda q: obs(q, "R0")[0] if np.isfinite(obs(q, "R0")[0]) else -1)
    rows = p["arrays"]["pair_alpha_eff_table"].reshape(-1, GN_BINS * B_BINS)
    mean = np.nanmean(rows, axis=0).reshape(GN_BINS, B_BINS)
    cnt = np.sum(np.isfinite(rows), axis=0).reshape(GN_BINS, B_BINS)
    se = (np.nanstd(rows, axis=0, ddof=1).reshape(GN_BINS, B_BINS) / np.sqrt(np.maximum(cnt, 1)))
    gn = (np.arange(GN_BINS) + 0.5) * GN_MAX / GN_BINS
    fig, ax = plt.subplots(figsize=(6, 4))
    for ib in range(B_BINS):
        ax.errorbar(gn, mean[:, ib], yerr=se[:, ib], fmt="o-", ms=3, label=f"b in [{ib / B_BINS:.1f}, {(ib + 1) / B_BINS:.1f})")
    ax.axhline(p["alpha"], color="k", ls=":", lw=0.8)
    ax.set_xlabel("incoming |g_n|")
    ax.set_ylabel("alpha_eff")
    ax.set_title(f"alpha={p['alpha']:g}, phi={p['phi']:g}, K={p['K']:g}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pair_alpha_eff_table.png"), dpi=110)
    plt.close(fig)


CAPTIONS = {
    "pair_R0_vs_bulk.png": "The scene's R0 = <n-1>/<n> against the bulk's R0 (recollisions observable) at the same "
                           "(alpha, phi, K, guard); dotted: equality.",
    "pair_boltzmann.png": "Enskog with the scene's collision sequence in place of one collision: "
                          "T/T_E = ((1-alpha^2)/eps)^(2/3), omega/omega_E = <n> sqrt(T/T_E), against the bulk.",
    "pair_Pn.png": "P(n), the number of collisions of the pair per trial, per K.",
    "pair_alpha_eff.png": "alpha_eff, the effective inelasticity eps and R0 against alpha, one curve per (phi, K).",
    "pair_alpha_eff_table.png": "alpha_eff against the incoming |g_n| per impact-parameter bin (the point with the "
                                "largest R0).",
    "pair_kernel.png": "The tabulated effective kernel P(g_out | g_in, b) in the first contact's frame, three "
                       "incoming cells (the point with the largest R0).",
}


def write_report(out):
    import base64
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>kickgas pair scene</title></head><body>",
             "<h1>The two-particle scene</h1><p>Definitions and findings: docs/pair-scene.md.</p>"]
    for name, caption in CAPTIONS.items():
        path = os.path.join(out, name)
        if not os.path.exists(path):
            continue
        with open(path, "rb") as f:
            data = base64.b64encode(f.read()).decode()
        parts.append(f"<figure><img src='data:image/png;base64,{data}'><figcaption>{caption}</figcaption></figure>")
    for name in ("pair_R0_vs_bulk.tsv", "pair_boltzmann.tsv"):
        path = os.path.join(out, name)
        if os.path.exists(path):
            with open(path) as f:
                rows = [line.rstrip("\n").split("\t") for line in f]
            parts.append(f"<h2>{name}</h2><table border='1' cellspacing='0'>")
            parts += ["<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows]
            parts.append("</table>")
    parts.append("</body></html>")
    with open(os.path.join(out, "pair_report.html"), "w") as f:
        f.write("\n".join(parts))


def kernel_figure(points, out):
    """P(g_out.n0, g_out.t0 | |g_n|, b) for three incoming |g_n| cells at the middle b bin."""
    pts = [p for p in points if "pair_kernel" in p["histograms"] and "pair_incoming" in p["histograms"]]
    if not pts:
        return
    p = max(pts, key=lambda q: obs(q, "R0")[0] if np.isfinite(obs(q, "R0")[0]) else -1)
    out_bins = 24
    kernel = p["histograms"]["pair_kernel"].counts.reshape(GN_BINS, B_BINS, out_bins, out_bins)
    incoming = p["histograms"]["pair_incoming"].counts.reshape(GN_BINS, B_BINS)
    ib = B_BINS // 2
    cells = (0, 2, 5)
    fig, axes = plt.subplots(1, len(cells), figsize=(4 * len(cells), 3.8))
    for ax, ig in zip(axes, cells):
        width = 8.0 / out_bins
        prob = kernel[ig, ib] / max(incoming[ig, ib], 1) / width ** 2
        im = ax.imshow(np.log10(np.where(prob > 0, prob, np.nan)).T, origin="lower", extent=(-4, 4, -4, 4),
                       cmap="viridis", aspect="equal")
        gn = (ig + 0.5) * GN_MAX / GN_BINS
        ax.set_title(f"|g_n| in [{ig * GN_MAX / GN_BINS:.1f}, {(ig + 1) * GN_MAX / GN_BINS:.1f}), "
                     f"b in [{ib / B_BINS:.1f}, {(ib + 1) / B_BINS:.1f})", fontsize=8)
        ax.plot([p["alpha"] * gn], [0], "r+", ms=10)
        ax.set_xlabel("g_out . n0")
        ax.set_ylabel("g_out . t0")
        fig.colorbar(im, ax=ax, label="log10 density")
    fig.suptitle(f"Effective kernel P(g_out | g_in, b): alpha={p['alpha']:g}, phi={p['phi']:g}, K={p['K']:g} "
                 f"(+: alpha |g_n|, one collision at the bin centre)", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pair_kernel.png"), dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", nargs="+", required=True, help="kickgas pair result files")
    ap.add_argument("--bulk", nargs="*", default=[], help="kickgas run summary JSON files")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    points = []
    for path in args.scene:
        res = kr.read_result(path)
        for p in res["points"]:
            p["guard"] = res["parameters"].get("collapse-guard", "")
            p["interruption_rate"] = res["parameters"].get("interruption-rate", "")
            points.append(p)
    bulk = load_bulk(args.bulk)
    r0_comparison(points, bulk, args.out)
    boltzmann_comparison(points, bulk, args.out)
    pn_figure(points, args.out)
    alpha_eff_figure(points, args.out)
    alpha_eff_table_figure(points, args.out)
    kernel_figure(points, args.out)
    write_report(args.out)
    for p in points:
        print(f"alpha={p['alpha']:g} phi={p['phi']:g} K={p['K']:g} guard={p['guard']}: R0 {fmt(*obs(p, 'R0'))}, "
              f"<n> {fmt(*obs(p, 'pair_collisions'))}, alpha_eff {fmt(*obs(p, 'pair_alpha_eff'))}, "
              f"eps {fmt(*obs(p, 'pair_inelasticity_eff'))}")


if __name__ == "__main__":
    main()
