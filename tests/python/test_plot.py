"""tools/plot and tools/analyse on a synthetic results database built from
schemas/results.sql: every figure is written (PNG and PDF) and is not blank,
a partial database skips figures without failing, and the analysis table is
written with the synthetic phi_c and beta. Runs the scripts as a user would
(subprocess, Debian's python), no C++ build needed."""
import os
import sqlite3
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.join(HERE, "..", "..", "tools")
sys.path.insert(0, HERE)
sys.path.insert(0, TOOLS)

import synthetic as syn  # noqa: E402
import synthetic_db  # noqa: E402
from grainpress_analysis import figures  # noqa: E402
from matplotlib import image as mpimg  # noqa: E402

ALL = [name for name, _ in figures.FIGURES]
# A blank (single-colour) image has variance 0; a figure with axes, text and
# curves on white has a grey-level variance of order 1e-2. 1e-4 sits far
# below any drawn figure and far above 8-bit quantisation noise of a blank one (0).
MIN_VARIANCE = 1e-4


def run(script, *args):
    return subprocess.run([sys.executable, os.path.join(TOOLS, script), *args], capture_output=True, text=True,
                          timeout=300)


class PlotFullDatabase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.db = synthetic_db.build(os.path.join(cls.tmp.name, "results.sqlite"))
        cls.out = os.path.join(cls.tmp.name, "figs")
        cls.plot = run("plot", cls.db, cls.out, "--dpi", "60")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_plot_exits_cleanly_and_skips_nothing(self):
        self.assertEqual(self.plot.returncode, 0, self.plot.stderr)
        self.assertNotIn("skipped", self.plot.stderr)

    def test_every_figure_exists_in_png_and_pdf_and_is_not_blank(self):
        for name in ALL:
            png = os.path.join(self.out, name + ".png")
            pdf = os.path.join(self.out, name + ".pdf")
            self.assertTrue(os.path.isfile(png), png)
            self.assertTrue(os.path.isfile(pdf), pdf)
            with open(pdf, "rb") as f:
                self.assertEqual(f.read(5), b"%PDF-", pdf)
            img = mpimg.imread(png)
            grey = img[..., :3].mean(axis=2)
            self.assertGreater(float(grey.var()), MIN_VARIANCE, png)

    def test_packing_picture_is_coloured_by_excess_strain(self):
        # blue discs dominate (no excess), white-ish ones exist where the dump's excess is high
        img = mpimg.imread(os.path.join(self.out, "fig02_packing.png"))[..., :3]
        blue = (img[..., 2] > img[..., 0] + 0.2)
        self.assertGreater(blue.mean(), 0.05)

    def test_analysis_table_is_written_with_the_synthetic_values(self):
        r = run("analyse", self.db, "--bootstrap", "0")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("phi_c", r.stdout)
        con = sqlite3.connect(self.db)
        rows = dict(((q, e), v) for q, e, v in con.execute("SELECT quantity, eps_p, value FROM analysis"))
        # tolerances as in test_fits.py (same curves and noise)
        self.assertAlmostEqual(rows[("phi_c", None)], syn.PHI_C, delta=1e-4)
        self.assertAlmostEqual(rows[("beta_pressure", None)], syn.BETA, delta=0.03)
        self.assertAlmostEqual(rows[("beta_frac_plastic", None)], syn.BETA, delta=0.03)
        self.assertAlmostEqual(rows[("decay_slope", None)], syn.DECAY, delta=0.02)
        for e in syn.EPS_P[1:]:
            self.assertIn(("phi_star", e), rows)
        # a second run replaces the rows instead of adding to them
        n = con.execute("SELECT COUNT(*) FROM analysis").fetchone()[0]
        con.close()
        self.assertEqual(run("analyse", self.db, "--bootstrap", "0").returncode, 0)
        con = sqlite3.connect(self.db)
        self.assertEqual(con.execute("SELECT COUNT(*) FROM analysis").fetchone()[0], n)
        con.close()


class PlotPartialDatabase(unittest.TestCase):
    def test_missing_data_skips_figures_with_a_message(self):
        with tempfile.TemporaryDirectory() as tmp:
            db = synthetic_db.build(os.path.join(tmp, "r.sqlite"), with_bulk=False, with_snapshot=False)
            con = sqlite3.connect(db)
            con.execute("DELETE FROM histograms")
            con.commit()
            con.close()
            out = os.path.join(tmp, "figs")
            r = run("plot", db, out, "--dpi", "40", "--only", "fig02", "--only", "fig07", "--only", "fig10",
                    "--only", "fig09")
            self.assertEqual(r.returncode, 0, r.stderr)
            for name in ("fig02_packing", "fig07_strain_elastic", "fig10_bulk"):
                self.assertIn(f"skipped {name}", r.stderr)
                self.assertFalse(os.path.exists(os.path.join(out, name + ".png")))
            self.assertTrue(os.path.isfile(os.path.join(out, "fig09_frac_plastic.png")))

    def test_empty_database_plots_nothing_and_analyses_nothing(self):
        with tempfile.TemporaryDirectory() as tmp:
            db = os.path.join(tmp, "empty.sqlite")
            con = sqlite3.connect(db)
            with open(synthetic_db.SCHEMA) as f:
                con.executescript(f.read())
            con.close()
            r = run("plot", db, os.path.join(tmp, "figs"))
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual(r.stderr.count("skipped"), len(ALL))
            a = run("analyse", db)
            self.assertEqual(a.returncode, 0, a.stderr)
            self.assertIn("nothing to analyse", a.stdout)
            con = sqlite3.connect(db)
            self.assertEqual(con.execute("SELECT COUNT(*) FROM analysis").fetchone()[0], 0)
            con.close()

    def test_missing_database_is_an_error_naming_the_file(self):
        r = run("plot", "/nonexistent/results.sqlite", tempfile.gettempdir())
        self.assertEqual(r.returncode, 2)
        self.assertIn("/nonexistent/results.sqlite", r.stderr)

    def test_snapshot_in_the_runners_layout_is_found(self):
        with tempfile.TemporaryDirectory() as tmp:
            db = synthetic_db.build(os.path.join(tmp, "r.sqlite"), with_bulk=False, with_snapshot=False)
            os.makedirs(os.path.join(tmp, "snapshots"))
            # campaign/run/jobs.cpp: <workdir>/snapshots/<compaction id>.phi<target %.6g>.dump
            synthetic_db.write_dump(os.path.join(tmp, "snapshots", "compact-0.05.phi0.7.dump"),
                                    np.random.default_rng(2), grains=2)
            from grainpress_analysis import queries
            con = queries.connect(db)
            found = queries.snapshot_paths(con, db)
            con.close()
            self.assertEqual(found, [(0.05, 0.7, os.path.join(tmp, "snapshots", "compact-0.05.phi0.7.dump"))])

    def test_snapshot_given_on_the_command_line_is_rendered(self):
        with tempfile.TemporaryDirectory() as tmp:
            dump = os.path.join(tmp, "s.dump")
            synthetic_db.write_dump(dump, np.random.default_rng(1), grains=2)
            db = os.path.join(tmp, "empty.sqlite")
            con = sqlite3.connect(db)
            with open(synthetic_db.SCHEMA) as f:
                con.executescript(f.read())
            con.close()
            r = run("plot", db, tmp, "--snapshot", dump, "--only", "fig02", "--dpi", "40")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertTrue(os.path.isfile(os.path.join(tmp, "fig02_packing.png")))


if __name__ == "__main__":
    unittest.main()
