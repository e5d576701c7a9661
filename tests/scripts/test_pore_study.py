#!/usr/bin/python3
"""Tests of scripts/pore_study.py (docs/pores.md "Pores and the optimal fine size").

    /usr/bin/python3 tests/scripts/test_pore_study.py            # helpers only
    GRANMIX_EXE=build/.../granmix /usr/bin/python3 tests/scripts/test_pore_study.py   # + end to end

The end-to-end test runs the study on the snapshots shipped in notebooks/data (N_B = 50 and
one mixture, 4000 at present, nu = 0.69 and 0.82, seed 1) with state JSON files rebuilt from notebooks/data/states.csv.
"""
import csv
import glob
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "scripts"))
import pore_study as ps  # noqa: E402


def fake_cache(bodies, throats, edges, cdf):
    return {"bodies": sorted(bodies), "throats": sorted(throats), "volume_edges": edges, "volume_cdf": cdf}


class Helpers(unittest.TestCase):
    def test_quantile_is_numpy_type_7(self):
        xs = [1.0, 2.0, 4.0, 8.0]
        # numpy.quantile(xs, q) for q = 0, 0.1, 0.5, 0.9, 1
        for q, want in ((0, 1.0), (0.1, 1.3), (0.5, 3.0), (0.9, 6.8), (1, 8.0)):
            self.assertAlmostEqual(ps.quantile(xs, q), want, places=12)
        self.assertTrue(math.isnan(ps.quantile([], 0.5)))

    def test_lattice_ratios(self):
        self.assertAlmostEqual(ps.R3, 0.1547005, places=6)
        self.assertAlmostEqual(ps.R6, 0.2247449, places=6)
        self.assertAlmostEqual(ps.R4, 0.4142136, places=6)
        self.assertAlmostEqual(ps.R8, 0.7320508, places=6)
        self.assertAlmostEqual(ps.R_P, 0.4783979, places=6)

    def test_access_fractions(self):
        # bodies 0.1 .. 0.4; void volume: half in bodies below 0.25, half above (edges 0, .25, .5)
        c = fake_cache([0.1, 0.2, 0.3, 0.4], [0.0, 0.05, 0.15, 0.25], [0.0, 0.25, 0.5], [0.0, 0.5, 1.0])
        a = ps.access(c, 0.2)
        self.assertEqual(a["touch"], 0.5)           # r_body <= r counts (0.1 and 0.2)
        self.assertEqual(a["host"], 0.5)
        self.assertEqual(a["pass"], 0.25)           # only 0.25 >= 0.2; the closed throat counts
        self.assertAlmostEqual(a["touch_vol"], 0.4)  # linear inside the first bin
        self.assertEqual(ps.access(c, 0.15)["pass"], 0.5)  # r_throat >= r counts (0.15, 0.25)
        self.assertEqual(ps.access(c, 0.6)["touch_vol"], 1.0)
        self.assertEqual(ps.access(c, 0.0)["touch"], 0.0)
        self.assertAlmostEqual(ps.access(c, 0.375)["touch_vol"], 0.75)

    def test_peak_refines_a_parabola_and_flags_the_edge(self):
        x0 = math.log(0.42)
        xs = [math.log(r) for r in (1.0, 0.63, 0.5, 0.397, 0.322)]
        ys = [1 - (x - x0) ** 2 for x in xs]
        p = ps.peak(xs, ys)
        self.assertTrue(p["reached"])
        self.assertAlmostEqual(math.exp(p["x_refined"]), 0.42, places=9)
        self.assertAlmostEqual(math.exp(p["x_grid"]), 0.397, places=9)  # the nearest sample
        self.assertAlmostEqual(math.exp(p["lo"]), 0.322, places=9)
        self.assertAlmostEqual(math.exp(p["hi"]), 0.5, places=9)
        mono = ps.peak(xs, [-x for x in xs])      # largest at the smallest r: not reached
        self.assertFalse(mono["reached"])
        self.assertIsNone(mono["x_refined"])
        self.assertAlmostEqual(math.exp(mono["x_grid"]), 0.322)
        self.assertIsNone(mono["lo"])

    def test_crossing(self):
        rs = [1.0, 0.63, 0.5, 0.397, 0.322]
        self.assertAlmostEqual(ps.crossing(rs, [0.4] * 5), 0.4, places=9)
        self.assertIsNone(ps.crossing(rs, [0.1] * 5))   # never reached in the sampled range
        # g(r) = sqrt(0.3 r): g = r at r = 0.3, outside the range -> None; at 0.45 inside
        self.assertAlmostEqual(ps.crossing(rs, [math.sqrt(0.45 * r) for r in rs]), 0.45, places=9)

    def test_contact_model_is_the_argmax(self):
        # every pore has radius 0.3: touch_vol jumps from 0 to 1 at r = 0.3, so
        # N_B T (r_A + r_B)^2 ~ r^-3 (1 + r)^2 is largest at the first r >= 0.3
        c = fake_cache([0.3] * 10, [0.1] * 10, [0.0, 0.2999999, 0.3], [0.0, 0.0, 1.0])
        r = ps.contact_model([c])
        self.assertGreaterEqual(r, 0.3)
        self.assertLess(r, 0.3 * 1.01)

    def test_update_doc_replaces_only_the_blocks(self):
        md = ("intro\n\n### Pores of the base material x\n\n| a |\n\n### Fines: measured fraction y\n\n| b |\n\n"
              "### Where K is largest z\n\n| c |\n\n### Predictors against the measured maximum w\n\n| d |\n")
        with tempfile.TemporaryDirectory() as tmp:
            doc = os.path.join(tmp, "d.md")
            with open(doc, "w") as f:
                f.write("top\n<!-- pore_study:base -->\nold\n<!-- /pore_study:base -->\nmid\n"
                        "<!-- pore_study:kmax -->\n<!-- /pore_study:kmax -->\nend\n")
            ps.update_doc(doc, md)
            ps.update_doc(doc, md)  # idempotent
            with open(doc) as f:
                text = f.read()
        self.assertEqual(text, "top\n<!-- pore_study:base -->\n| a |\n<!-- /pore_study:base -->\nmid\n"
                               "<!-- pore_study:kmax -->\n| c |\n\n| d |\n<!-- /pore_study:kmax -->\nend\n")


@unittest.skipUnless(os.environ.get("GRANMIX_EXE"), "GRANMIX_EXE not set")
class EndToEnd(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.runs = os.path.join(self.tmp.name, "runs")
        rows = list(csv.DictReader(open(os.path.join(REPO, "notebooks", "data", "states.csv"))))
        self.n = 0
        for h5 in sorted(glob.glob(os.path.join(REPO, "notebooks", "data", "runs", "nb*_seed1", "state_nu*.h5"))):
            run = os.path.basename(os.path.dirname(h5))
            n_b = int(run[2:].split("_")[0])
            nu = float(os.path.basename(h5)[len("state_nu"):-3])
            row = [r for r in rows if int(float(r["N_B_total"])) == n_b and int(float(r["seed"])) == 1
                   and abs(float(r["nu_nominal"]) - nu) < 1e-9][0]
            state = {}
            for k, v in row.items():
                try:
                    state[k] = float(v) if v != "" else None
                except ValueError:
                    state[k] = v
            os.makedirs(os.path.join(self.runs, run), exist_ok=True)
            dst = os.path.join(self.runs, run, os.path.basename(h5))
            os.symlink(h5, dst)
            with open(dst[:-3] + ".json", "w") as f:
                json.dump(state, f)
            self.n += 1
        self.assertGreaterEqual(self.n, 4, "notebooks/data should ship 4 snapshots of seed 1")

    def tearDown(self):
        self.tmp.cleanup()

    def study(self, granmix, *extra):
        cmd = [sys.executable, os.path.join(REPO, "scripts", "pore_study.py"), "--runs", self.runs,
               "--cache", os.path.join(self.tmp.name, "cache"), "--granmix", granmix,
               "--data", os.path.join(self.tmp.name, "data"), "--settle", "0", *extra]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=600)

    def table(self, name):
        with open(os.path.join(self.tmp.name, "data", name)) as f:
            return list(csv.DictReader(f))

    def test_study_on_the_shipped_snapshots(self):
        exe = os.path.abspath(os.environ["GRANMIX_EXE"])
        res = self.study(exe, "--figures", os.path.join(self.tmp.name, "fig"))
        self.assertEqual(res.returncode, 0, res.stderr)
        for f in ("pore_study_distributions.png", "pore_study_access.png", "pore_study_kmax.png"):
            self.assertGreater(os.path.getsize(os.path.join(self.tmp.name, "fig", f)), 10000)
        states = self.table("states.csv")
        self.assertEqual(len(states), self.n)
        # the cached radii are those of `granmix pores --species A`
        # the mixture with the most fines among the shipped snapshots (notebooks/update_data.py)
        shipped = glob.glob(os.path.join(self.runs, "nb*_seed1", "state_nu0.8200.h5"))
        h5 = max(shipped, key=lambda p: int(re.search(r"nb(\d+)_seed", p).group(1)))
        nb_big = re.search(r"nb(\d+)_seed", h5).group(1)
        self.assertNotEqual(nb_big, "50", "the shipped data should hold a mixture snapshot")
        out = os.path.join(self.tmp.name, "p.csv")
        summary = json.loads(subprocess.run([exe, "pores", h5, "--species", "A", "--out", out],
                                            capture_output=True, text=True, check=True).stdout.splitlines()[-1])
        row = [r for r in states if r["n_b"] == nb_big and abs(float(r["nu"]) - 0.82) < 1e-9][0]
        self.assertAlmostEqual(float(row["bodies_per_A"]), summary["bodies"] / 1000, places=4)
        self.assertAlmostEqual(float(row["body_q50"]), summary["body_radius"]["q50"] / summary["r_A"], places=4)
        self.assertAlmostEqual(float(row["throat_q90"]), summary["throat_radius"]["q90"] / summary["r_A"], places=4)
        for r in states:
            for k in ("touch", "touch_vol", "pass", "touch_base", "touch_vol_base", "pass_base", "fines_active"):
                self.assertTrue(0 <= float(r[k]) <= 1, (k, r[k]))
            if r["n_b"] == "50":   # r_B = r_A: every pore is smaller than a fine, no throat passable
                self.assertEqual(float(r["touch"]), 1.0)
                self.assertEqual(float(r["pass"]), 0.0)
        self.assertEqual(len(self.table("base.csv")), 2)       # the monodisperse run, two nu
        sums = {}
        for r in self.table("distributions.csv"):
            k = (r["skeleton"], r["n_b"], r["nu"], r["kind"])
            n, v = sums.get(k, (0.0, 0.0))
            sums[k] = (n + float(r["number"]), v + (float(r["volume"]) if r["volume"] else 0.0))
        self.assertEqual(len(sums), 2 * (self.n + 2))           # bodies, throats of A and of all
        for k, (n, v) in sums.items():
            self.assertAlmostEqual(n, 1.0, delta=1e-3, msg=k)
            if k[3] == "body":
                self.assertAlmostEqual(v, 1.0, delta=1e-3, msg=k)
        kmax = self.table("kmax.csv")
        self.assertEqual([round(float(r["nu"]), 2) for r in kmax], [0.69, 0.82])
        for r in kmax:
            self.assertAlmostEqual(float(r["paper"]), ps.R_P * (1 - math.log(float(r["nu"]) / float(r["nu_c0"]))),
                                   places=4)
        # a rerun reads the cache only: a binary that cannot run must not be needed
        res = self.study("/nonexistent/granmix", "--no-figures")
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertEqual(self.table("states.csv"), states)


if __name__ == "__main__":
    unittest.main(verbosity=2)
