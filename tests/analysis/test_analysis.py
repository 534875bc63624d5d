#!/usr/bin/python3
"""Tests of analysis/: kickgas_results.py, figures.py, report.py, and the `kickgas theory` command
they take their theory curves from.

    /usr/bin/python3 tests/analysis/test_analysis.py [-v]

Runs on synthetic result files written by make_fake_result.py (the full set of observables and
a thermo-only file; these, like the figures, need a kickgas binary for `kickgas theory`:
KICKGAS_BINARY, else build/kickgas) and, when the environment variable KICKGAS_BINARY names a kickgas binary
whose `run --output` writes a result file, on a real tiny run too (skipped otherwise, with the
reason). Registered with ctest as `analysis` (label unit).
"""
import base64
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
ANALYSIS = os.path.join(ROOT, "analysis")
sys.path.insert(0, ANALYSIS)
sys.path.insert(0, HERE)

import h5py  # noqa: E402
import numpy as np  # noqa: E402

import kickgas_results as kr  # noqa: E402
import make_fake_result  # noqa: E402

PYTHON = "/usr/bin/python3"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def check_png(testcase, data, where):
    """A PNG: signature, an IHDR chunk with a sane size, and a correct IHDR CRC."""
    testcase.assertGreater(len(data), 1000, f"{where}: suspiciously small PNG ({len(data)} bytes)")
    testcase.assertEqual(data[:8], PNG_SIGNATURE, f"{where}: not a PNG")
    length, kind = struct.unpack(">I4s", data[8:16])
    testcase.assertEqual(kind, b"IHDR", where)
    width, height = struct.unpack(">II", data[16:24])
    testcase.assertTrue(100 <= width <= 5000 and 100 <= height <= 5000, f"{where}: {width}x{height}")
    crc = struct.unpack(">I", data[16 + length:20 + length])[0]
    testcase.assertEqual(crc, zlib.crc32(data[12:16 + length]) & 0xFFFFFFFF, f"{where}: IHDR CRC")


def run_script(script, *args, timeout=300):
    return run_scripts((script, *args), timeout=timeout)[0]


def run_scripts(*calls, timeout=300):
    """Runs analysis scripts [(script, arg, ...), ...] concurrently; returns their stdouts."""
    procs = [(c, subprocess.Popen([PYTHON, os.path.join(ANALYSIS, c[0]), *c[1:]], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)) for c in calls]
    outs = []
    for c, proc in procs:
        stdout, stderr = proc.communicate(timeout=timeout)
        if proc.returncode != 0:
            raise AssertionError(f"{' '.join(c)} failed ({proc.returncode}):\n{stdout}\n{stderr}")
        outs.append(stdout)
    return outs


def theory(*args):
    """The JSON of `kickgas theory ARGS` (the binary as the analysis finds it)."""
    proc = subprocess.run([kr.kickgas_binary(), "theory", *args], capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        raise AssertionError(f"kickgas theory {' '.join(args)} failed ({proc.returncode}): {proc.stderr}")
    return json.loads(proc.stdout)


class TheoryCommand(unittest.TestCase):
    """`kickgas theory`, the only source of the analysis's theory, against known numbers."""

    def test_known_values(self):
        t2 = theory("--dimension", "2", "--phi", "0.2", "--alpha", "0,0.5,1", "--curves", "references")
        ref = {k: v["value"] for k, v in t2["references"].items()}
        self.assertEqual(t2["alpha"], [0.0, 0.5, 1.0])
        self.assertAlmostEqual(ref["cos_psi12_coll"][1], -0.2334062260353303, places=12)   # docs/theory.md
        self.assertAlmostEqual(ref["psi12_deg_coll"][1], 107.13008769833314, places=9)
        # chi_E at phi = 0.2 from the Henderson equation of state Z = (1 + phi^2/8)/(1 - phi)^2 = 1 + 2 phi chi_E.
        henderson = (1.0 + 0.2 ** 2 / 8.0) / 0.8 ** 2
        self.assertAlmostEqual(t2["constants"]["chi_E"], (henderson - 1.0) / 0.4, places=13)
        self.assertAlmostEqual(ref["Y"][1], (henderson - 1.0) / 0.4, places=13)
        self.assertAlmostEqual(ref["Z"][2], henderson, places=13)                # Z_E(alpha = 1)
        self.assertAlmostEqual(ref["Z"][1], 1.0 + 1.5 * 0.2 * (henderson - 1.0) / 0.4, places=13)
        self.assertAlmostEqual(ref["a2"][0], 16.0 / 185.0, places=14)
        self.assertAlmostEqual(ref["a2"][2], 0.0, places=15)
        self.assertAlmostEqual(ref["c1c2_dyn"][1], 0.125, places=15)
        self.assertAlmostEqual(ref["sqrt1mb2_coll"][0], math.pi / 4.0, places=14)
        self.assertAlmostEqual(ref["frac_gn_below_0p1"][1], -math.expm1(-0.005), places=15)
        self.assertIsNone(ref["T_over_TE"][2])              # no T_E without driving
        self.assertEqual(t2["references"]["Z"]["equation"], "(13)")
        self.assertEqual(t2["references"]["Z"]["equation_label"], "eq:pressmc")
        t3 = theory("--dimension", "3", "--phi", "0.2", "--alpha", "0.5", "--curves", "references")
        self.assertAlmostEqual(t3["references"]["cos_psi12_coll"]["value"][0], -0.16094757082487300, places=12)
        self.assertAlmostEqual(t3["references"]["b_coll"]["value"][0], 2.0 / 3.0, places=14)
        self.assertAlmostEqual(t3["constants"]["chi_E"], 1.8 / (2.0 * 0.8 ** 3), places=13)   # Carnahan-Starling

    def test_distributions_and_moments(self):
        t = theory("--dimension", "2", "--phi", "0.2", "--alpha", "0.3", "--curves", "distributions", "--bins", "400")
        for name, inside in (("P_b", 1.0), ("P_cos_psi12", 1.0), ("P_g", 1.0), ("P_G", 1.0), ("P_v", 1.0),
                             ("P_c1c2", 0.99), ("f_c", 1.0), ("P_log10_gn", 1.0)):
            d = t["distributions"][name]
            w = np.diff(d["edges"])
            for curve in [d["maxwellian"]] + d.get("sonine", []):
                self.assertAlmostEqual(float(np.dot(curve, w)), inside, delta=0.011 if inside < 1 else 2e-4, msg=name)
        self.assertEqual(len(t["distributions"]["P_g"]["sonine"]), 1)
        m = theory("--dimension", "2", "--phi", "0.2", "--alpha", "0.5", "--curves", "references",
                   "--measured", "B_1_1=1,B_3_1=1,B_2_2=1:0.01,T_over_TE=1")
        self.assertAlmostEqual(m["from_moments"]["c1c2_coll"]["value"], -0.25, places=14)    # eq. a16, Enskog
        self.assertAlmostEqual(m["from_moments"]["Z"]["value"], m["references"]["Z"]["value"][0], places=14)
        self.assertGreater(m["from_moments"]["Z"]["stderr"], 0.0)
        self.assertAlmostEqual(m["references"]["Gamma_over_GammaE_T"]["value"][0], 1.0, places=14)

    def test_table_agrees_with_the_docs(self):
        """Every name of the C++ table is documented in docs/observables.md, and every equation it
        cites has the number docs/theory.md gives it."""
        info = theory("--phi", "0.2", "--alpha", "0.5", "--curves", "info")["info"]
        with open(os.path.join(ROOT, "docs", "observables.md"), encoding="utf-8") as fh:
            observables_md = fh.read()
        with open(os.path.join(ROOT, "docs", "theory.md"), encoding="utf-8") as fh:
            numbers = dict(re.findall(r"\| `([^`]+)` \| \(([0-9A.]+)\)", fh.read()))
        family = re.compile(r"^(B|b)_\d_\d|_cut0p\d+$|^frac_gn_below_|^n_contact_1em\d$")
        for name, entry in info.items():
            self.assertTrue(entry["description"], name)
            if not family.search(name):
                self.assertIn(f"`{name}`", observables_md, name)
            labels = [x for x in entry["equation_label"].split(", ") if x]
            nums = [x.strip("()") for x in entry["equation"].split(", ") if x]
            self.assertEqual([numbers.get(x) for x in labels], nums, name)

    def test_bad_input(self):
        for args in ([], ["--phi", "2"], ["--phi", "0.2", "--dimension", "4"], ["--phi", "0.2", "--curves", "x"],
                     ["--phi", "0.2", "--measured", "T_over_TE=1"]):
            proc = subprocess.run([kr.kickgas_binary(), "theory", *args], capture_output=True, text=True, timeout=60)
            self.assertEqual(proc.returncode, 2, args)
            self.assertIn("kickgas theory: error:", proc.stderr)


class FakeResultFile(unittest.TestCase):
    """Reader, figures and report on a synthetic file with every observable."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="kickgas-analysis-")
        cls.path = os.path.join(cls.tmp, "fake.h5")
        make_fake_result.make_fake_result(cls.path, alphas=(0.0, 0.3, 0.6, 0.9, 1.0), phis=(0.05, 0.2), N=800,
                                          replicas=2, batches=6, seed=3)
        cls.res = kr.read_result(cls.path)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_metadata_and_points(self):
        r = self.res
        self.assertEqual(r["h5md"]["version"], [1, 1])
        self.assertEqual(r["h5md"]["creator"]["name"], "kickgas")
        self.assertEqual(r["parameters"]["N"], "800")
        self.assertEqual(len(r["points"]), 10)
        p = r["points"][0]
        self.assertEqual((p["alpha"], p["phi"], p["N"], p["dim"], p["K"]), (0.0, 0.05, 800, 2, 10.0))
        self.assertEqual(sorted(kr.scan_groups(r["points"])), [(0.05, 800, 10.0, 2), (0.2, 800, 10.0, 2)])
        # every label of a point or a scan states K (the legends and captions use these)
        self.assertEqual(kr.point_label(p), "alpha=0, phi=0.05, K=10")
        self.assertEqual(kr.group_label((0.05, 800, 10.0, 2)), "phi=0.05, N=800, K=10")
        import figures
        for f in (figures.fig_temperature_omega(r), figures.fig_a2(r), figures.fig_energy_balance(r)):
            labels = [t.get_text() for ax in f.fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
            self.assertTrue(any("K=10" in t for t in labels), labels)
            figures.plt.close(f.fig)

    def test_observables_equal_the_datasets_and_the_series(self):
        with h5py.File(self.path, "r") as f:
            for p in self.res["points"]:
                g = f["points"][p["name"]]
                for name in ("T_over_TE", "omega_over_omegaE", "Z", "a2", "B_0_0", "c1c2_coll", "Y_minus"):
                    if name not in g["observables"]:
                        continue
                    ds = g["observables"][name][()]
                    o = p["observables"][name]
                    self.assertEqual((o["mean"], o["stderr"], o["samples"]), tuple(float(v) for v in ds))
                    s = g["replicas"]["series"][name][()]
                    self.assertTrue(np.isnan(s).any(), "the fake series are NaN-padded")
                    vals = s[np.isfinite(s)]
                    self.assertAlmostEqual(o["mean"], vals.mean(), places=12)
                    self.assertAlmostEqual(o["stderr"], vals.std(ddof=1) / math.sqrt(vals.size), places=12)
                    np.testing.assert_array_equal(p["series"][name], s)
        undriven = [p for p in self.res["points"] if p["alpha"] == 1.0]
        self.assertTrue(undriven and all("T_over_TE" not in p["observables"] for p in undriven))
        self.assertIn("heavy tail", self.res["points"][0]["observables"]["B_0_0"]["note"])

    def test_theory_attributes_as_kickgas_writes_them(self):
        for p in self.res["points"]:
            for name in ("Z", "a2", "cos_psi12_coll", "Y_minus"):
                o = p["observables"][name]
                self.assertTrue(o["description"] and o["equation_label"] and o["reference_basis"], name)
            self.assertAlmostEqual(p["observables"]["Y_minus"]["reference"], p["chi_E"], places=14)
            if p["alpha"] < 1.0:   # the Appendix relations need T/T_E
                self.assertIn("from_moments", p["observables"]["c1c2_coll"])
                self.assertAlmostEqual(p["observables"]["B_3_3"]["reference"], 1.0 - 1.0 / p["N"], places=14)
            h = p["histograms"]["P_cos_psi12"]
            self.assertEqual(h.theory_density.shape, h.counts.shape)
            self.assertIn("molecular chaos", h.theory_basis)

    def test_histogram_densities(self):
        for p in self.res["points"]:
            for name in ("P_b", "P_g", "P_v", "P_c1c2", "P_cos_psi12"):
                h = p["histograms"][name]
                inside = h.counts.sum() / h.total
                self.assertAlmostEqual(float((h.density * h.widths).sum()), inside, places=12)
                self.assertLessEqual(inside, 1.0)
            # Molecular chaos at alpha = 1: P(b) uniform, within 5 Poisson standard errors per bin
            if p["alpha"] == 1.0:
                h = p["histograms"]["P_b"]
                self.assertLess(np.max(np.abs(h.density - 1.0) / h.density_err), 5.0)

    def test_profiles_from_arrays(self):
        """g(r) & co. from replicas/arrays: the mean of all per-batch rows, on the note's r grid."""
        with h5py.File(self.path, "r") as f:
            for p in self.res["points"]:
                g, gm, gp, cc = (p["profiles"][k] for k in ("g_r", "g_r_minus", "g_r_plus", "c1c2_r"))
                self.assertIn("mean of the per-batch rows", g.method)
                np.testing.assert_allclose(g.r, 1.0 + 0.02 * (np.arange(150) + 0.5), rtol=1e-13)
                arr = f["points"][p["name"]]["replicas"]["arrays"]["g_r"][()]
                lengths = f["points"][p["name"]]["replicas"]["array_lengths"]["g_r"][()]
                rows = np.concatenate([arr[r, :lengths[r]].reshape(-1, 150) for r in range(arr.shape[0])])
                self.assertEqual(rows.shape[0], 6 + 5)          # the last replica has a batch less
                np.testing.assert_allclose(g.value, rows.mean(axis=0), rtol=1e-12)
                np.testing.assert_allclose(g.error, rows.std(axis=0, ddof=1) / math.sqrt(rows.shape[0]), rtol=1e-10)
                self.assertLess(abs(float(np.mean(g.value[g.r > 3.0])) - 1.0), 0.03)
                np.testing.assert_allclose(g.value, 0.5 * (gm.value + gp.value), rtol=1e-12)   # eq. sumY
                y, e = kr.extrapolate_to_contact(gm)
                self.assertTrue(np.isfinite(y) and e > 0)
                if p["phi"] == 0.2:
                    snap = p["snapshot"]
                    np.testing.assert_array_equal(snap["time"], [123.0, 124.0])
                    self.assertEqual(snap["x"].shape, (2, 800))
                else:
                    self.assertIsNone(p["snapshot"])

    def test_names_are_read_as_written(self):
        """The reader keeps the file's names: no renaming, unknown names pass through."""
        path = os.path.join(self.tmp, "names.h5")
        with h5py.File(path, "w") as f:
            g = f.create_group("points/point_000")
            g.attrs["alpha"], g.attrs["phi"], g.attrs["N"], g.attrs["dim"] = 0.5, 0.2, 100, 2
            g.create_dataset("observables/B_0_0", data=[2.0, 0.1, 10])
            g.create_dataset("observables/not_a_kickgas_name", data=[1.5, 0.01, 10])
            h = g.create_group("histograms/f_c")
            h.create_dataset("counts", data=np.array([1, 2, 3], np.uint64))
            h.create_dataset("edges", data=[0.0, 1.0, 2.0, 3.0])
            h.attrs["lo"], h.attrs["hi"], h.attrs["underflow"], h.attrs["overflow"] = 0.0, 3.0, 0, 4
        p = kr.read_result(path)["points"][0]
        self.assertEqual(p["observables"]["B_0_0"]["mean"], 2.0)
        self.assertEqual(p["observables"]["not_a_kickgas_name"]["mean"], 1.5)
        self.assertEqual(sorted(p["histograms"]), ["f_c"])
        h = p["histograms"]["f_c"]
        np.testing.assert_allclose(h.edges, [0, 1, 2, 3])
        np.testing.assert_allclose(h.density, np.array([1, 2, 3]) / 10.0)
        self.assertEqual(p["profiles"], {})
        self.assertIsNone(p["snapshot"])

    def test_figures_and_report(self):
        out = os.path.join(self.tmp, "figs")
        report = os.path.join(self.tmp, "report.html")
        stdout, _ = run_scripts(("figures.py", self.path, "--out", out, "--dpi", "50"),
                                ("report.py", self.path, "--out", report, "--dpi", "40"))
        pngs = sorted(f for f in os.listdir(out) if f.endswith(".png"))
        for f in pngs:
            with open(os.path.join(out, f), "rb") as fh:
                check_png(self, fh.read(), f)
        expected = ["fig01_T_omega", "fig02_a2"] + [
            f"{k}_phi{phi}" for phi in ("0.05", "0.2") for k in (
                "fig03_g_r", "fig04_contact", "fig05_pressure", "fig06_B_nn", "fig07_B_0m_B_n0",
                "fig08_collisional_averages", "fig09_c1c2_r", "fig10_c1c2_contact", "fig11_P_b",
                "fig12_P_cos_psi12", "fig13_P_c1c2", "fig16_P_c_collapse", "tab1_recollisions",
                "extra_P_g_P_G", "extra_speed_distribution")] + [
            "fig14_snapshots_alpha0_phi0.2", "fig15_cold_hot_alpha0_phi0.2", "extra_energy_balance"]
        for key in expected:
            self.assertIn(key + ".png", pngs)
        self.assertNotIn("skipped", stdout)
        with open(os.path.join(out, "recollisions_phi0.2.tsv")) as fh:
            lines = fh.read().splitlines()
        self.assertEqual(lines[0].split("\t")[:2], ["alpha", "R0_percent"])
        self.assertEqual(len(lines), 1 + 5)
        with open(report, encoding="utf-8") as fh:
            text = fh.read()
        self.check_report(text, len(pngs))
        self.assertIn("<th>K</th>", text)
        self.assertIn("alpha = 0.3, phi = 0.2, N = 800", text)
        t = self.res["points"][0]["observables"]["T_over_TE"]
        self.assertIn(f"{t['mean']:.6g}", text)      # the per-point table prints the dataset's mean

    def check_report(self, text, nfigures):
        self.assertTrue(text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>"))
        images = re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", text)
        self.assertEqual(len(images), nfigures)
        for i, b64 in enumerate(images):
            check_png(self, base64.b64decode(b64), f"embedded image {i}")
        self.assertNotRegex(text, r"(?i)(https?:|ftp:|//[a-z0-9.-]+\.[a-z]{2,}/)")
        self.assertNotRegex(text, r"(?i)<(script|link|iframe)\b")
        self.assertEqual(len(re.findall(r"(?i)\bsrc=", text)), nfigures)   # nothing else is loaded
        self.assertIn("<table>", text)
        self.assertIn("Measured values and kinetic theory", text)
        self.assertIn("&plusmn;", text)


class ThermoOnlyFile(unittest.TestCase):
    """A file with only the thermo series: the figures it can, and notes for the rest."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="kickgas-analysis-thermo-")
        cls.path = os.path.join(cls.tmp, "thermo.h5")
        make_fake_result.make_fake_result(cls.path, alphas=(0.2, 0.8, 1.0), phis=(0.2,), N=500, replicas=1,
                                          batches=4, thermo_only=True)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_figures_and_report(self):
        out = os.path.join(self.tmp, "figs")
        report = os.path.join(self.tmp, "report.html")
        stdout, _ = run_scripts(("figures.py", self.path, "--out", out, "--dpi", "50"),
                                ("report.py", self.path, "--out", report, "--dpi", "40"))
        pngs = sorted(os.listdir(out))
        self.assertEqual(pngs, ["extra_energy_balance.png", "fig01_T_omega.png", "fig02_a2.png",
                                "fig05_pressure_phi0.2.png"])
        self.assertIn("skipped fig11_P_b: no P_b histogram", stdout)
        with open(report, encoding="utf-8") as fh:
            text = fh.read()
        FakeResultFile.check_report(self, text, 4)
        self.assertIn("Not drawn", text)
        self.assertIn("no B_n_n observables", text)


class RealRun(unittest.TestCase):
    """A tiny real run (skipped when KICKGAS_BINARY is not set; a failed run is a failure)."""

    @classmethod
    def setUpClass(cls):
        cls.binary = os.environ.get("KICKGAS_BINARY", "")
        cls.tmp = tempfile.mkdtemp(prefix="kickgas-analysis-real-")
        cls.path = os.path.join(cls.tmp, "x.h5")
        cls.skip = cls.failure = None
        if not cls.binary or not os.access(cls.binary, os.X_OK):
            cls.skip = "KICKGAS_BINARY not set or not executable"
            return
        probe = subprocess.run([cls.binary, "run", "--observables", "no-such-observable"], capture_output=True,
                               text=True, timeout=60)
        m = re.search(r"allowed: ([^\n]*)", probe.stderr)
        names = [n.strip() for n in m.group(1).split(",")] if m else ["thermo"]
        cmd = [cls.binary, "run", "--alpha", "0.5,0.9", "--phi", "0.2", "--N", "200", "--production", "20",
               "--equilibration", "5", "--replicas", "2", "--quiet", "--output", cls.path,
               "--observables", ",".join(names)]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=cls.tmp)
        if proc.returncode != 0 or not os.path.exists(cls.path):
            cls.failure = f"kickgas run --output did not write a result file (exit {proc.returncode}): " \
                          f"{proc.stderr.strip()[-300:]}"
            return
        with h5py.File(cls.path, "r") as f:
            if "points" not in f:
                cls.failure = "the result file has no /points group"

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def setUp(self):
        if self.skip:
            self.skipTest(self.skip)
        if self.failure:
            self.fail(self.failure)

    def test_reader_numbers(self):
        res = kr.read_result(self.path)
        self.assertEqual(len(res["points"]), 2)
        self.assertEqual(sorted(p["alpha"] for p in res["points"]), [0.5, 0.9])
        with h5py.File(self.path, "r") as f:
            for p in res["points"]:
                self.assertEqual((p["phi"], p["N"], p["replicas"]), (0.2, 200, 2))
                obs = f["points"][p["name"]]["observables"]
                for name in ("T_over_TE", "omega_over_omegaE", "Z", "a2"):
                    ds = obs[name][()]
                    self.assertEqual(p["observables"][name]["mean"], float(ds[0]))
                    s = p["series"][name]
                    self.assertEqual(s.shape[0], 2)
                    vals = s[np.isfinite(s)]
                    self.assertAlmostEqual(float(ds[0]), float(vals.mean()), delta=1e-12 * max(1.0, abs(ds[0])))
                    self.assertEqual(int(ds[2]), vals.size)
                self.assertGreater(p["observables"]["T_over_TE"]["mean"], 0.9)
                eb = p["observables"]["energy_balance"]          # exactly 1 in the steady state
                self.assertLess(abs(eb["mean"] - 1.0), 5.0 * eb["stderr"] + 0.01)

    def test_theory_attributes(self):
        """Every observable of a real run has its entry of the C++ table, and its reference and the
        histograms' theory densities are those of `kickgas theory` at the point."""
        res = kr.read_result(self.path)
        for p in res["points"]:
            means = {n: (o["mean"], o["stderr"]) for n, o in p["observables"].items()}
            t = theory("--dimension", str(p["dim"]), "--phi", repr(p["phi"]), "--alpha", repr(p["alpha"]),
                       "--curves", "references", "--injection-factor", repr(1.0 - 1.0 / p["N"]), "--measured",
                       ",".join(f"{n}={m!r}" for n, (m, e) in sorted(means.items()) if math.isfinite(m)))
            for name, o in p["observables"].items():
                self.assertTrue(o.get("description"), f"{name}: no description (no entry in observable_info.cpp)")
                self.assertIn("units", o, name)
                ref = t["references"].get(name)
                if ref is None or ref["value"][0] is None:
                    self.assertNotIn("reference", o, name)
                    continue
                self.assertAlmostEqual(o["reference"], ref["value"][0], delta=1e-13 * max(1.0, abs(o["reference"])),
                                       msg=name)
                self.assertEqual(o["reference_basis"], ref["basis"], name)
                if name in t["from_moments"]:
                    self.assertAlmostEqual(o["from_moments"], t["from_moments"][name]["value"], places=12, msg=name)
            self.assertAlmostEqual(p["observables"]["cos_psi12_coll"]["reference"], -0.2334062260353303, places=12)
            self.assertEqual(p["observables"]["T_over_TE"]["reference_temperature"], "T_E")
            self.assertIn("Gamma_over_GammaE_T", t["references"])
            for name in ("P_b", "P_g", "P_cos_psi12", "f_c"):
                h = p["histograms"][name]
                self.assertEqual(h.theory_density.shape, h.counts.shape, name)
                self.assertAlmostEqual(float((h.theory_density * h.widths).sum()), 1.0, delta=2e-3, msg=name)
            np.testing.assert_allclose(p["histograms"]["P_b"].theory_density, 1.0, rtol=1e-12)   # uniform in 2D

    def test_figures_and_report(self):
        out = os.path.join(self.tmp, "figs")
        report = os.path.join(self.tmp, "report.html")
        run_scripts(("figures.py", self.path, "--out", out, "--dpi", "50"),
                    ("report.py", self.path, "--out", report, "--dpi", "40"))
        pngs = sorted(os.listdir(out))
        self.assertIn("fig01_T_omega.png", pngs)
        for f in pngs:
            if f.endswith(".png"):
                with open(os.path.join(out, f), "rb") as fh:
                    check_png(self, fh.read(), f)
        with open(report, encoding="utf-8") as fh:
            FakeResultFile.check_report(self, fh.read(), len([f for f in pngs if f.endswith(".png")]))

    def test_run_table_on_two_ranks(self):
        """jobs/run_table.sh with the real binary: two rows (disjoint replicas of the same points)
        on 2 MPI ranks, kickgas merge, analysis."""
        out = os.path.join(self.tmp, "table")
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                   OMPI_MCA_rmaps_base_oversubscribe="1")
        proc = subprocess.run([os.path.join(ROOT, "jobs", "run_table.sh"),
                               os.path.join(ROOT, "jobs", "scans", "smoke.tsv"), "--out", out, "--np", "2",
                               "--bin", self.binary], capture_output=True, text=True, env=env, timeout=600)
        if proc.returncode != 0 and "unknown command 'merge'" in proc.stdout + proc.stderr:
            self.skipTest("kickgas merge is not available yet")
        self.assertEqual(proc.returncode, 0, proc.stdout[-2000:] + proc.stderr[-2000:])
        res = kr.read_result(os.path.join(out, "merged.h5"))
        self.assertEqual([(p["alpha"], p["phi"]) for p in res["points"]], [(0.5, 0.2), (0.9, 0.2)])
        for p in res["points"]:
            self.assertEqual(sorted(p["replica_table"]["replica"].tolist()), [0, 1])
            s = p["series"]["T_over_TE"]
            self.assertAlmostEqual(p["observables"]["T_over_TE"]["mean"], float(s[np.isfinite(s)].mean()),
                                   delta=1e-12)
        self.assertTrue(os.path.exists(os.path.join(out, "report.html")))


class RealRun3D(unittest.TestCase):
    """Hard spheres: a tiny real 3D run with every observable, and figures.py's figure set on it
    (skipped when KICKGAS_BINARY is not set; a failed run is a failure)."""

    FIGURES = ["fig01_T_omega", "fig02_a2", "fig03_g_r_phi0.2", "fig04_contact_phi0.2", "fig05_pressure_phi0.2",
               "fig06_B_nn_phi0.2", "fig07_B_0m_B_n0_phi0.2", "fig08_collisional_averages_phi0.2",
               "fig09_c1c2_r_phi0.2", "fig10_c1c2_contact_phi0.2", "fig11_P_b_phi0.2", "fig12_P_cos_psi12_phi0.2",
               "fig13_P_c1c2_phi0.2", "fig14_snapshots_alpha0.5_phi0.2", "fig14_snapshots_alpha0.9_phi0.2",
               "fig15_cold_hot_alpha0.5_phi0.2", "fig15_cold_hot_alpha0.9_phi0.2", "fig16_P_c_collapse_phi0.2",
               "tab1_recollisions_phi0.2", "extra_P_g_P_G_phi0.2", "extra_speed_distribution_phi0.2",
               "extra_energy_balance"]

    def test_figure_set(self):
        binary = os.environ.get("KICKGAS_BINARY", "")
        if not binary or not os.access(binary, os.X_OK):
            self.skipTest("KICKGAS_BINARY not set or not executable")
        tmp = tempfile.mkdtemp(prefix="kickgas-analysis-3d-")
        self.addCleanup(shutil.rmtree, tmp, ignore_errors=True)
        path = os.path.join(tmp, "x3.h5")
        proc = subprocess.run([binary, "run", "--dim", "3", "--alpha", "0.5,0.9", "--phi", "0.2", "--N", "200",
                               "--production", "20", "--equilibration", "5", "--replicas", "2", "--quiet",
                               "--output", path, "--observables",
                               "velocity,rates,moments,collisional,structure,recollisions,snapshot"],
                              capture_output=True, text=True, timeout=600, cwd=tmp)
        self.assertEqual(proc.returncode, 0, proc.stderr[-2000:])
        res = kr.read_result(path)
        self.assertEqual([int(p["dim"]) for p in res["points"]], [3, 3])
        out = os.path.join(tmp, "figs")
        stdout = run_script("figures.py", path, "--out", out, "--dpi", "40")
        self.assertNotIn("skipped", stdout)
        pngs = sorted(f[:-4] for f in os.listdir(out) if f.endswith(".png"))
        self.assertEqual(pngs, sorted(self.FIGURES))
        for f in pngs:
            with open(os.path.join(out, f + ".png"), "rb") as fh:
                check_png(self, fh.read(), f)


class CommandLineErrors(unittest.TestCase):
    """Bad input to the analysis scripts: a usage error naming the file or option, exit status 2,
    no traceback."""

    def run_script(self, script, *args):
        return subprocess.run([PYTHON, os.path.join(ROOT, "analysis", script)] + list(args),
                              capture_output=True, text=True)

    def test_bad_files_and_options(self):
        tmp = tempfile.mkdtemp(prefix="kickgas-cli-")
        try:
            garbage = os.path.join(tmp, "garbage.h5")
            with open(garbage, "w") as f:
                f.write("not HDF5")
            out = os.path.join(tmp, "out")
            cases = [("figures.py", [os.path.join(tmp, "missing.h5"), "--out", out], "missing.h5"),
                     ("figures.py", [garbage, "--out", out], "garbage.h5"),
                     ("report.py", [garbage, "--out", os.path.join(tmp, "r.html")], "garbage.h5"),
                     ("figures.py", [garbage, "--out", out, "--dpi", "0"], "--dpi")]
            for script, args, named in cases:
                proc = self.run_script(script, *args)
                self.assertEqual(proc.returncode, 2, (script, args, proc.stderr))
                self.assertIn(named, proc.stderr)
                self.assertNotIn("Traceback", proc.stderr)
            # The theory curves need `kickgas theory`: a binary that cannot give them is named.
            fake = os.path.join(tmp, "fake.h5")
            make_fake_result.make_fake_result(fake, alphas=(0.5,), phis=(0.2,), N=100, replicas=1, batches=3,
                                              thermo_only=True)
            for script, out_arg in (("figures.py", out), ("report.py", os.path.join(tmp, "r.html"))):
                proc = subprocess.run([PYTHON, os.path.join(ROOT, "analysis", script), fake, "--out", out_arg],
                                      capture_output=True, text=True, env=dict(os.environ, KICKGAS_BINARY="/bin/false"))
                self.assertEqual(proc.returncode, 2, (script, proc.stderr))
                self.assertIn("kickgas theory", proc.stderr)
                self.assertNotIn("Traceback", proc.stderr)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


class JobScripts(unittest.TestCase):
    """jobs/ without Slurm: syntax, the cost model, and run_table.sh end to end with the stand-in
    binary (tests/slurm/fake_kickgas.py); tests/slurm/run_slurm_test.sh covers Slurm itself."""

    def test_shell_syntax(self):
        jobs = os.path.join(ROOT, "jobs")
        for f in ("scan_array.sbatch", "merge.sbatch", "submit_scan.sh", "run_table.sh"):
            path = os.path.join(jobs, f)
            self.assertTrue(os.access(path, os.X_OK), f)
            subprocess.run(["bash", "-n", path], check=True)
        subprocess.run(["bash", "-n", os.path.join(ROOT, "tests", "slurm", "run_slurm_test.sh")], check=True)

    def test_cost_model(self):
        # The model of docs/jobs.md, "Cost", written out again: explicit kicks cost 0.6 us per
        # pair collision plus 2 K kicks at 36, 15, 5 ns (K = 10, 100, 1000; log-linear between),
        # times sqrt(0.2 / phi) below phi = 0.2; the bridge engine 3.3 us + 0.9 us log10(K / 1000).
        def kick(K, phi):
            t = {10: 36e-9, 100: 15e-9, 1000: 5e-9}[K] if K in (10, 100, 1000) else None
            if t is None:
                a, b = (10, 100) if K < 100 else (100, 1000)
                f = math.log(K / a) / math.log(b / a)
                t = {10: 36e-9, 100: 15e-9}[a] * (1 - f) + {100: 15e-9, 1000: 5e-9}[b] * f
            return t * math.sqrt(0.2 / min(phi, 0.2))
        explicit = lambda K, phi: 0.6e-6 + 2 * K * kick(K, phi)
        bridge = lambda K: 3.3e-6 + 0.9e-6 * math.log10(max(K, 10) / 1000)
        out = subprocess.run([PYTHON, os.path.join(ROOT, "jobs", "cost.py"),
                              os.path.join(ROOT, "jobs", "scans", "paper-phi0.2.tsv")],
                             capture_output=True, text=True, check=True).stdout
        # 12 points x 8 replicas x (200 + 2000) x 5041 collisions, K per row (the table's
        # --kicks-per-collision: 1000 for 7 alphas, 100 for 2, 10 for 3)
        collisions = 8 * 2200 * 5041
        seconds = collisions * sum(n * explicit(K, 0.2) for n, K in ((7, 1000), (2, 100), (3, 10)))
        self.assertIn(f"total {seconds / 3600:.2f} core-hours", out)
        out = subprocess.run([PYTHON, os.path.join(ROOT, "jobs", "cost.py"),
                              os.path.join(ROOT, "jobs", "scans", "paper-phi0.05.tsv")],
                             capture_output=True, text=True, check=True).stdout
        seconds05 = collisions * sum(n * explicit(K, 0.05) for n, K in ((7, 1000), (2, 100), (3, 10)))
        self.assertIn(f"total {seconds05 / 3600:.2f} core-hours", out)
        out = subprocess.run([PYTHON, os.path.join(ROOT, "jobs", "cost.py"),
                              os.path.join(ROOT, "jobs", "scans", "paper-small-alpha-K100.tsv")],
                             capture_output=True, text=True, check=True).stdout
        # (five alphas at phi = 0.05 and five at 0.2, K = 100)
        small = 5 * 8 * 2200 * 5041 * (explicit(100, 0.05) + explicit(100, 0.2))
        self.assertIn(f"total {small / 3600:.2f} core-hours", out)
        # The bridge engine, from a row's options, at K = 1000, 300 (between the fitted K) and 3.
        tmp = tempfile.mkdtemp(prefix="kickgas-cost-")
        try:
            table = os.path.join(tmp, "bridge.tsv")
            with open(table, "w") as f:
                f.write("0.5 0.2 2 0 1 --N 1000 --kicks-per-collision 1000 --engine bridge\n"
                        "0.5,0.6 0.05 1 0 2 --N 1000 --kicks-per-collision 3 --engine bridge\n"
                        "0.5 0.05 1 0 3 --N 1000 --kicks-per-collision 300\n")
            out = subprocess.run([PYTHON, os.path.join(ROOT, "jobs", "cost.py"), table],
                                 capture_output=True, text=True, check=True).stdout
            per = 250 * 1000  # (kickgas's default run length: 50 + 200 collisions per particle)
            seconds_b = per * (2 * bridge(1000) + 2 * bridge(3) + explicit(300, 0.05))
            self.assertIn(f"total {seconds_b / 3600:.2f} core-hours", out)
            self.assertIn("bridge", out)
            with open(table, "w") as f:
                f.write("0.5 0.2 1 0 1 --engine brige\n")
            bad = subprocess.run([PYTHON, os.path.join(ROOT, "jobs", "cost.py"), table], capture_output=True, text=True)
            self.assertNotEqual(bad.returncode, 0)
            self.assertIn("--engine brige", bad.stderr)
            self.assertNotIn("Traceback", bad.stderr)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        # Calibrated to a machine twice as fast at K = 10: half the cost.
        out = subprocess.run([PYTHON, os.path.join(ROOT, "jobs", "cost.py"), "--rate-K10",
                              str(2.0 / explicit(10, 0.2)),
                              os.path.join(ROOT, "jobs", "scans", "paper-phi0.2.tsv")],
                             capture_output=True, text=True, check=True).stdout
        self.assertIn(f"total {seconds / 2 / 3600:.2f} core-hours", out)
        bad = subprocess.run([PYTHON, os.path.join(ROOT, "jobs", "cost.py"), "--rate-K10", "0",
                              os.path.join(ROOT, "jobs", "scans", "paper-phi0.2.tsv")],
                             capture_output=True, text=True)
        self.assertNotEqual(bad.returncode, 0)
        self.assertIn("--rate-K10", bad.stderr)
        for args, named in ((["--ntasks", "0", os.path.join(ROOT, "jobs", "scans", "paper-phi0.2.tsv")], "--ntasks"),
                            ([os.path.join(ROOT, "jobs", "scans", "no-such-table.tsv")], "no-such-table.tsv")):
            bad = subprocess.run([PYTHON, os.path.join(ROOT, "jobs", "cost.py")] + args, capture_output=True, text=True)
            self.assertNotEqual(bad.returncode, 0)
            self.assertIn(named, bad.stderr)
            self.assertNotIn("Traceback", bad.stderr)

    def test_run_table_with_standin(self):
        tmp = tempfile.mkdtemp(prefix="kickgas-run-table-")
        try:
            out = os.path.join(tmp, "out")
            env = dict(os.environ, FAKE_KICKGAS_SECONDS="0")
            proc = subprocess.run([os.path.join(ROOT, "jobs", "run_table.sh"),
                                   os.path.join(ROOT, "jobs", "scans", "smoke.tsv"), "--out", out, "--np", "1",
                                   "--bin", os.path.join(ROOT, "tests", "slurm", "fake_kickgas.py")],
                                  capture_output=True, text=True, env=env, timeout=300)
            self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
            res = kr.read_result(os.path.join(out, "merged.h5"))
            self.assertEqual([(p["alpha"], p["phi"]) for p in res["points"]], [(0.5, 0.2), (0.9, 0.2)])
            for p in res["points"]:
                self.assertEqual(sorted(p["replica_table"]["replica"].tolist()), [0, 1])
                s = p["series"]["T_over_TE"]
                self.assertAlmostEqual(p["observables"]["T_over_TE"]["mean"], float(s[np.isfinite(s)].mean()),
                                       places=12)
            self.assertTrue(os.path.exists(os.path.join(out, "report.html")))
            self.assertTrue(os.path.exists(os.path.join(out, "figures", "fig01_T_omega.png")))
            # a second run finds every row done and only merges again
            proc = subprocess.run([os.path.join(ROOT, "jobs", "run_table.sh"),
                                   os.path.join(ROOT, "jobs", "scans", "smoke.tsv"), "--out", out, "--np", "1",
                                   "--no-analysis", "--bin", os.path.join(ROOT, "tests", "slurm", "fake_kickgas.py")],
                                  capture_output=True, text=True, env=env, timeout=300)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            self.assertEqual(proc.stdout.count("done ("), 2)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
