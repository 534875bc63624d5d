#!/usr/bin/python3
"""Writes one self-contained HTML report for a kickgas result file.

    analysis/report.py RESULT.h5 --out REPORT.html [--dpi 90]

The report opens in a browser with no network: the figures are embedded as base64 PNG, the
style sheet is inline, and there are no links to anything outside the file. It holds the run
metadata (creator, code version, every run option, K, N, ...), a summary table and, per point,
a table of every measured value with its standard error beside its kinetic-theory reference
(the `reference` attribute kickgas writes on observables/NAME, with its basis) and the deviation in standard errors, the figures of
analysis/figures.py with their captions, and notes on what is missing and why.
"""
import argparse
import base64
import datetime
import html
import io
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figures  # noqa: E402  (sets the Agg backend)
import kickgas_results as kr  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SUMMARY_COLUMNS = ["T_over_TE", "omega_over_omegaE", "omega_over_omegaE_T", "Z", "energy_balance", "a2",
                   "B_0_0", "B_2_2", "chi_minus", "Y_minus", "c1sq_coll", "c1c2_coll", "cos_psi12_coll",
                   "b_coll", "R0", "R1"]
Z_FLAG = 3.0   # deviations beyond this many standard errors are highlighted

STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 1200px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.25em; margin-top: 2em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.05em; }
table { border-collapse: collapse; font-size: 0.82em; margin: 0.5em 0 1em 0; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
td.dev { background: #fde2e2; } .th { color: #777; font-size: 0.9em; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #444; max-width: 1000px; }
.note { color: #8a5300; } details { margin: 0.4em 0; } code { background: #f6f6f6; }
"""



def _fmt(x, digits=5):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "&ndash;"
    return f"{x:.{digits}g}"


def _pm(mean, se):
    if se is None or not math.isfinite(se):
        return _fmt(mean)
    return f"{_fmt(mean)} &plusmn; {_fmt(se, 2)}"


def _z(mean, se, ref):
    if ref is None or se is None or not math.isfinite(se) or se <= 0:
        return None
    return (mean - ref) / se


def comparison_rows(p):
    """[(name, mean, stderr, samples, ref, basis, z, note)] for every observable of the point."""
    rows = []
    order = kr.THERMO + kr.COLLISIONAL + kr.STRUCTURE + kr.B_NAMES + kr.SMALL_B_NAMES
    names = [n for n in order if n in p["observables"]] + \
            sorted(n for n in p["observables"] if n not in order)
    for n in names:
        o = p["observables"][n]
        rv = kr.reference(p, n)
        basis = o.get("reference_basis", "") if rv is not None else ""
        if n in ("R0", "R1"):
            paper = kr.PAPER_RECOLLISIONS.get(round(p["alpha"], 2))
            if paper is not None and abs(p["phi"] - 0.2) < 1e-9:
                rv, basis = paper[0 if n == "R0" else 1] / 100.0, "paper's MD table (phi = 0.2, N = 5000), not theory"
        rows.append((n, o["mean"], o["stderr"], o["samples"], rv, basis, _z(o["mean"], o["stderr"], rv), o["note"]))
    return rows


def _metadata(res):
    h = res["h5md"]
    par = res["parameters"]
    pts = res["points"]
    out = ["<table>"]

    def row(k, v):
        out.append(f"<tr><th class='l'>{html.escape(k)}</th><td class='l'>{v}</td></tr>")

    row("result file", html.escape(os.path.abspath(res["path"])))
    if "creator" in h:
        row("creator", html.escape(f"{h['creator'].get('name', '?')} {h['creator'].get('version', '')}"))
    if "author" in h:
        row("author", html.escape(h["author"].get("name", "")))
    if h.get("version"):
        row("H5MD version", ".".join(str(v) for v in h["version"]))
    row("code version", html.escape(par.get("code_version", "?")))
    Ns = sorted({p.get("N") for p in pts if p.get("N") is not None})
    Ks = sorted({p.get("K") for p in pts if p.get("K") is not None})
    row("N (particles)", html.escape(", ".join(str(n) for n in Ns) or par.get("N", "?")))
    row("K (kicks per Enskog mean free time)",
        html.escape(", ".join(f"{k:g}" for k in Ks) or par.get("kicks-per-collision", "?")))
    row("dimension", html.escape(", ".join(str(d) for d in sorted({p.get("dim", 2) for p in pts}))))
    row("points", str(len(pts)))
    reps = sorted({p.get("replicas") for p in pts if p.get("replicas") is not None})
    row("replicas per point", html.escape(", ".join(str(r) for r in reps)))
    row("collisions (all points)", _fmt(float(sum(p.get("collisions", 0) or 0 for p in pts)), 4))
    row("report written", datetime.datetime.now().strftime("%Y-%m-%d %H:%M"))
    out.append("</table>")
    out.append("<details><summary>All run options (the file's /parameters group)</summary><table>")
    for k in sorted(par):
        out.append(f"<tr><th class='l'>{html.escape(k)}</th><td class='l'>{html.escape(par[k])}</td></tr>")
    out.append("</table></details>")
    return "\n".join(out)


def _points_table(res):
    cols = ["name", "alpha", "phi", "N", "dim", "K", "driven", "replicas", "collisions", "failed", "chi_E",
            "omega_E", "xi0_squared", "box_length"]
    out = ["<table><tr>" + "".join(f"<th>{c}</th>" for c in cols) + "</tr>"]
    for p in res["points"]:
        failed = p["replica_table"].get("failed")
        nfail = int(np.count_nonzero(failed)) if failed is not None else 0
        vals = []
        for c in cols:
            v = nfail if c == "failed" else p.get(c)
            vals.append(html.escape(str(v)) if isinstance(v, (str, int)) and not isinstance(v, bool)
                        else _fmt(v if v is None else float(v)))
        out.append("<tr>" + "".join(f"<td>{v}</td>" for v in vals) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _summary_table(res):
    pts = res["points"]
    cols = [c for c in SUMMARY_COLUMNS if any(c in p["observables"] for p in pts)]
    out = ["<p>Measured mean &plusmn; standard error; below it, in grey, the kinetic-theory reference "
           f"(Enskog / molecular chaos, see the per-point tables). Cells more than {Z_FLAG:g} standard "
           "errors from the reference are shaded.</p>",
           "<table><tr><th>alpha</th><th>phi</th><th>N</th><th>K</th><th>R</th>" +
           "".join(f"<th>{html.escape(c)}</th>" for c in cols) + "</tr>"]
    for p in pts:
        rows = {r[0]: r for r in comparison_rows(p)}
        cells = [_fmt(p.get("alpha")), _fmt(p.get("phi")), str(p.get("N")), _fmt(p.get("K")), str(p.get("replicas"))]
        tds = [f"<td>{c}</td>" for c in cells]
        for c in cols:
            r = rows.get(c)
            if r is None:
                tds.append("<td>&ndash;</td>")
                continue
            cls = " class='dev'" if r[6] is not None and abs(r[6]) > Z_FLAG else ""
            ref = f"<br><span class='th'>{_fmt(r[4])}</span>" if r[4] is not None else ""
            tds.append(f"<td{cls}>{_pm(r[1], r[2])}{ref}</td>")
        out.append("<tr>" + "".join(tds) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _point_tables(res):
    out = []
    for p in res["points"]:
        rows = comparison_rows(p)
        title = (f"{p['name']}: alpha = {p.get('alpha'):g}, phi = {p.get('phi'):g}, N = {p.get('N')}, "
                 f"K = {_fmt(p.get('K'))}, {p.get('replicas')} replicas")
        out.append(f"<details><summary>{html.escape(title)} ({len(rows)} observables)</summary>")
        out.append("<table><tr><th class='l'>observable</th><th>measured</th><th>stderr</th><th>samples</th>"
                   "<th>theory</th><th>(meas - theory)/stderr</th><th class='l'>reference</th>"
                   "<th class='l'>note</th></tr>")
        for n, mean, se, samples, ref, basis, z, note in rows:
            cls = " class='dev'" if z is not None and abs(z) > Z_FLAG else ""
            out.append(f"<tr><td class='l'>{html.escape(n)}</td><td>{_fmt(mean, 6)}</td><td>{_fmt(se, 2)}</td>"
                       f"<td>{_fmt(samples)}</td><td>{_fmt(ref, 6)}</td><td{cls}>{_fmt(z, 3)}</td>"
                       f"<td class='l'>{html.escape(basis)}</td><td class='l note'>{html.escape(note)}</td></tr>")
        out.append("</table>")
        if p["histograms"]:
            hists = [f"{html.escape(k)} ({int(h.total)} entries, {h.counts.shape[0]} bins)"
                     for k, h in p["histograms"].items()]
            out.append("<p>Histograms: " + ", ".join(hists) + "</p>")
        out.append("</details>")
    return "\n".join(out)


def _recollision_tables(res):
    out = []
    for key, gp in kr.scan_groups(res["points"]).items():
        rows = figures.recollision_rows(gp)
        if not rows:
            continue
        out.append(f"<h3>Recollisions, {html.escape(kr.group_label(key))}</h3>")
        out.append("<table><tr><th>alpha</th><th>R0 (%)</th><th>R1 (%)</th><th>paper R0 (%)</th>"
                   "<th>paper R1 (%)</th></tr>")
        for a, r0, r1 in rows:
            paper = kr.PAPER_RECOLLISIONS.get(round(a, 2))
            cells = [_fmt(a)]
            for r in (r0, r1):
                cells.append(_pm(100 * r[0], 100 * r[1]) if r is not None else "&ndash;")
            cells += [_fmt(paper[0]), _fmt(paper[1])] if paper else ["&ndash;", "&ndash;"]
            out.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        out.append("</table><p class='th'>Paper: MD at phi = 0.2, N = 5000 (its Table 1).</p>")
    return "\n".join(out)


def _png_base64(fig, dpi):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def build_report(res, dpi=90):
    """The HTML text of the report."""
    parts = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'>",
             f"<title>kickgas report: {html.escape(os.path.basename(res['path']))}</title>",
             f"<style>{STYLE}</style></head><body>",
             f"<h1>kickgas report: {html.escape(os.path.basename(res['path']))}</h1>",
             "<p>Randomly driven inelastic hard disks (Pagonabarraga, Trizac, van Noije &amp; Ernst). Units "
             "sigma = m = 1 and T_E = 1 (driven points); theory: docs/theory.md (the reference attributes of the file and `kickgas theory`); "
             "figures and conventions: docs/analysis.md.</p>",
             "<h2>Run</h2>", _metadata(res), "<h3>Points</h3>", _points_table(res),
             "<h2>Measured values and kinetic theory</h2>", _summary_table(res),
             "<h3>All observables, per point</h3>", _point_tables(res), _recollision_tables(res)]
    figs, skipped, notes = [], [], []
    for r in figures.build_figures(res):
        if r.fig is None:
            skipped.append(r)
            continue
        b64 = _png_base64(r.fig, dpi)
        r.fig = None
        cap = html.escape(r.caption)
        extra = "".join(f"<br><span class='note'>Note: {html.escape(n)}</span>" for n in r.notes)
        figs.append(f"<figure id='{html.escape(r.key)}'><img alt='{html.escape(r.title)}' "
                    f"src='data:image/png;base64,{b64}'><figcaption><b>{html.escape(r.title)}.</b> {cap}{extra}"
                    "</figcaption></figure>")
    parts.append(f"<h2>Figures ({len(figs)})</h2>")
    parts.extend(figs)
    parts.append("<h2>Not drawn, and other notes</h2><ul>")
    for r in figures._collapse_skips(skipped):
        parts.append(f"<li><b>{html.escape(r.key.split('_phi')[0])}</b> ({html.escape(r.title)}): "
                     f"{html.escape(r.skipped)}</li>")
    for p in res["points"]:
        for prob in p["problems"]:
            notes.append(f"{p['name']}: {prob}")
        failed = p["replica_table"].get("failed")
        if failed is not None and np.count_nonzero(failed):
            errors = p["replica_table"].get("error")
            reps = p["replica_table"].get("replica", np.arange(len(failed)))
            for k in np.flatnonzero(failed):
                why = kr._text(errors[k]) if errors is not None and k < len(errors) else ""
                notes.append(f"{p['name']} ({kr.point_label(p)}): replica {int(reps[k])} "
                             f"failed{': ' + why if why else ''}")
    parts.extend(f"<li class='note'>{html.escape(n)}</li>" for n in notes)
    if not skipped and not notes:
        parts.append("<li>none</li>")
    parts.append("</ul></body></html>")
    return "\n".join(parts), len(figs), skipped


def main(argv=None):
    ap = argparse.ArgumentParser(description="Write a self-contained HTML report for a kickgas result file.")
    ap.add_argument("result")
    ap.add_argument("--out", required=True, help="REPORT.html")
    ap.add_argument("--dpi", type=int, default=90)
    a = ap.parse_args(argv)
    if a.dpi <= 0:
        ap.error(f"--dpi {a.dpi}: must be a positive number of dots per inch")
    res = kr.read_result_or_exit(ap, a.result)
    kr.require_theory_or_exit(ap)
    text, nfig, skipped = build_report(res, dpi=a.dpi)
    tmp = a.out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, a.out)
    print(f"wrote {a.out}: {nfig} figures, {len(res['points'])} points, {len(figures._collapse_skips(skipped))} "
          f"figure kinds skipped, {len(text) / 1e6:.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
