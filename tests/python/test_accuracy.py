"""tools/accuracy on a synthetic results database (schemas/results.sql) holding a
one-at-a-time sweep with known injected errors: the references are the ones
the rules name, the injected errors in P, phi, frac_plastic, K_P and G_P come
back within their stated uncertainties, and the figure is written and not
blank. Runs the script as a user would (subprocess, Debian's python).

The synthetic study: phi(strain) = PHI0 exp(3 strain) (1 + delta) with the
run's delta (the grains' volume changed by the knob), P/E_eff =
A (phi - PHI_C)^{3/2} (1 + injected), frac_plastic, K_P and G_P linear in phi
(so moving the reference along the slope between its targets is exact) plus
injected errors. Time-series rows carry phi with the binomial noise of 2e4
random points, as the runner's do; targets are taken at the first row whose
noisy phi reaches them, as the runner does; measurements carry phi_err,
K_P_err, G_P_err and Gaussian noise of that size.

Where the tolerances come from: every recovered error must lie within
4 of its own reported standard errors of the injected one (a 4-sigma band:
with ~100 checks, a false failure has probability ~1e-2 x 6e-5) plus a
bias allowance: 2e-4 in relative P from the local quadratic's curvature
bias on (phi - phi_c)^{3/2} (its second derivative times h^2/10 with h
~1e-3 in strain, relative to P at phi - phi_c = 0.02). The uncertainties
must also be small enough to tell the injected errors apart from zero
(at least 3 sigma), so the test cannot pass with huge error bars.
"""
import json
import math
import os
import sqlite3
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.join(HERE, "..", "..", "tools")
SCHEMA = os.path.join(HERE, "..", "..", "schemas", "results.sql")
sys.path.insert(0, TOOLS)

from grainpress_analysis import accuracy  # noqa: E402
from matplotlib import image as mpimg  # noqa: E402

E_EFF = 3.0 * 1.24 * (1.0 - 2.0 * 0.25) / (2.0 - 2.0 * 0.25 * 0.25)
PHI0, PHI_C, A = 0.50, 0.555, 0.3
TARGETS = [0.58, 0.62, 0.70, 0.78]
MIN_VARIANCE = 1e-4   # as in test_plot.py: a blank image has grey-level variance 0
N_TRACK = 20000       # campaign/run/jobs.hpp tracking_points

# Real job parameters (jobs.params: the JSON of the canonical string, campaign/store/params_json.hpp,
# as the planner stores them), with holes for the knobs; infinities are 1e999 in the JSON text.
SCENE = {"format": "gp-scene-v1", "kind": "grains", "count": 8, "radius": 3, "smooth": True,
         "solid": {"phi_insert": 0.65, "bond_cutoff": 1.5}, "jamming_pressure": 1e-06, "jamming_expansion": 1.0002,
         "seed": 1}


def compaction_params(dt, skin, rate):
    seg = {"rate": rate, "until_strain": math.inf, "until_phi": None}
    return {"format": "gp-compaction-v1", "scene": SCENE, "seed": 1,
            "effects": ["bonds", "plasticity", "contacts", "contact_cubic", "damping"],
            "model": {"k": 1, "k_contact": 1, "k_cubic": 50, "gamma": 1, "damping_weight": True, "d": 1, "mass": 1,
                      "eps_p": 0.05, "cap": "r0"},
            "protocol": {"dt": dt, "skin": skin, "schedule": [seg],
                         "stop": {"phi": 0.85, "pressure": None, "volumetric_strain": None}, "thermo_every": 100}}


def measure_params(cid, target, points, sampler):
    return {"parent": cid, "format": "gp-measure-v1", "phi_target": target, "phi_points": points,
            "phi_sampler": sampler, "moduli": True, "bulk_strain": 0.0006, "shear_strain": 0.0004, "strains": False,
            "snapshot": False}


def p_true(phi):
    return A * np.clip(phi - PHI_C, 0, None) ** 1.5


def fp_true(phi):
    return 0.2 * np.clip(phi - 0.6, 0, None)


def k_true(phi):
    return 0.05 + 0.8 * (phi - 0.55)


def g_true(phi):
    return 0.02 + 0.3 * (phi - 0.55)


# name: (dt, skin, rate, points, sampler, injected: P rel, delta (grain volume), frac_plastic abs, K rel, G rel,
#        phi offset of the measurements (measurement knobs), wall s, rows)
BASE = dict(dt=0.1, skin=0.3, rate=1e-5, points=1000000, sampler="random", p=0.0, delta=0.0, fp=0.0, k=0.0, g=0.0,
            mphi=0.0, wall=50.0, rows=1500)
RUNS = {
    "base": dict(p=0.02, k=0.01),
    "dt0.025": dict(dt=0.025, wall=200.0),                        # the dt reference
    "dt0.05": dict(dt=0.05, p=0.005, wall=100.0),
    "dt0.2": dict(dt=0.2, p=0.08, fp=0.004, k=0.05, g=-0.04, wall=25.0),
    "skin0.1": dict(skin=0.1, p=-0.03, wall=60.0),
    "skin1": dict(skin=1.0, wall=45.0),                          # the skin reference (largest)
    "rate1e-3": dict(rate=1e-3, p=0.3, delta=-0.004, k=-0.1, wall=2.0, rows=300),
    "rate1e-6": dict(rate=1e-6, wall=500.0, rows=3000),          # the schedule reference (slowest)
    "pts1e4": dict(points=10000, mphi=0.02, wall=50.5),          # 4 of its phi_err: a bias, to be seen
    "pts1e7": dict(points=10000000, wall=58.0),                  # the points reference (most)
    "sobol": dict(sampler="sobol", mphi=-0.0015, wall=50.6),
}
PHI_ERR = {10000: 5e-3, 1000000: 5e-4, 10000000: 1.6e-4}
STRAIN_MAX = math.log(0.83 / PHI0) / 3


def spec(name):
    s = dict(BASE)
    s.update(RUNS[name])
    return s


def build(path, seed=3):
    rng = np.random.default_rng(seed)
    con = sqlite3.connect(path)
    with open(SCHEMA) as f:
        con.executescript(f.read())
    con.execute("INSERT INTO campaigns (id, name, file, spec) VALUES (1, 'acc', 'acc.yaml', '')")

    def job(jid, kind, parent, params, variant, wall, extra=None):
        p = dict(params, variant=variant)
        p.update(extra or {})
        con.execute("INSERT INTO jobs (id, campaign_id, kind, parent_id, params, eps_p, seed, status, wall_seconds) "
                    "VALUES (?, 1, ?, ?, ?, 0.05, 1, 'done', ?)",
                    (jid, kind, parent, json.dumps(p).replace("Infinity", "1e999"), wall))
        con.execute("INSERT INTO campaign_jobs VALUES (1, ?)", (jid,))

    job("build", "build", None, SCENE, 0, 2.0)
    compactions = {}
    ts = ("INSERT INTO timeseries (job_id, step, time, strain, phi, pressure, pxx, pyy, pzz, pxy, pxz, pyz, "
          "e_kinetic, e_bond, e_contact, contacts, frac_plastic, max_strain) "
          "VALUES (?, ?, ?, ?, ?, ?, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, ?, 0)")
    for v, name in enumerate(RUNS):
        s = spec(name)
        canon = compaction_params(s["dt"], s["skin"], s["rate"])
        key = json.dumps(canon, sort_keys=True)
        if key not in compactions:
            cid = f"c-{name}"
            compactions[key] = cid
            strain = np.linspace(0, STRAIN_MAX, s["rows"])
            phi = PHI0 * np.exp(3 * strain) * (1 + s["delta"])
            noisy = np.clip(phi + rng.standard_normal(len(phi)) * np.sqrt(phi * (1 - phi) / N_TRACK), 0, 1)
            p = p_true(phi) * (1 + s["p"])
            fp = fp_true(phi) + s["fp"] * (phi > 0.6)
            time = strain / s["rate"]
            con.executemany(ts, [(cid, i * 100, time[i], strain[i], noisy[i], p[i] * E_EFF, fp[i])
                                 for i in range(len(strain))])
            # targets: the first row whose noisy phi reaches each (the runner's rule)
            states = {}
            for t in TARGETS:
                i = int(np.argmax(noisy >= t))
                states[t] = (strain[i], phi[i], p[i], fp[i])
            compactions[key + "states"] = states
            job(cid, "compact", "build", canon, v, s["wall"] - 2.0)
            compactions[key + "wall"] = s["wall"] - 2.0
        cid = compactions[key]
        states = compactions[key + "states"]
        for t in TARGETS:
            mid = f"m-{name}-{t:g}"
            # the run's wall time: its compaction plus its own four measurement jobs
            job(mid, "measure", cid, measure_params(cid, t, s["points"], s["sampler"]), v,
                (s["wall"] - compactions[key + "wall"]) / len(TARGETS), {"target_phi": t})
            e, phi, p, fp = states[t]
            err = PHI_ERR[s["points"]] if s["sampler"] == "random" else 3e-4
            k, g = k_true(phi) * (1 + s["k"]), g_true(phi) * (1 + s["g"])
            ke, ge = 0.004 * k, 0.004 * g
            # Measurement-only variants share the compaction: their rows are keyed by
            # their own job id (the measurements table has one row per job and target).
            row_id = cid if name not in ("pts1e4", "pts1e7", "sobol") else mid
            con.execute("INSERT INTO measurements (job_id, target_phi, step, strain, phi, phi_err, phi_points, "
                        "pressure, K_P, K_P_err, G_P, G_P_err, nu_P, nu_P_err, frac_plastic) "
                        "VALUES (?, ?, 0, ?, ?, ?, ?, ?, ?, ?, ?, ?, 0.3, 0.01, ?)",
                        (row_id, t, e, phi + s["mphi"] + err * rng.standard_normal(), err, s["points"], p * E_EFF,
                         (k + ke * rng.standard_normal()) * E_EFF, ke * E_EFF,
                         (g + ge * rng.standard_normal()) * E_EFF, ge * E_EFF, fp))
    con.commit()
    con.close()
    return path


def expected(name, ref, quantity, phi_star):
    """(error, relative?) that the definitions (tools/grainpress_analysis/accuracy.py) give
    for the injected values."""
    s, r = spec(name), spec(ref)
    meas_knob = name in ("pts1e4", "sobol")
    e_ref = math.log(phi_star / (PHI0 * (1 + r["delta"]))) / 3       # strain where the reference reaches phi*
    phi_run = PHI0 * math.exp(3 * e_ref) * (1 + s["delta"])           # the run's phi there
    dm = s["mphi"] - r["mphi"]                                         # measured-phi offset (same state)
    if quantity == "phi":
        return (dm if meas_knob else phi_run - phi_star), False
    if quantity == "P":
        if meas_knob:   # -(dlnP/dphi) x phi error
            return -1.5 / (phi_star - PHI_C) * dm, True
        return p_true(phi_run) * (1 + s["p"]) / (p_true(phi_star) * (1 + r["p"])) - 1, True
    if quantity == "frac_plastic":
        if meas_knob:
            return -0.2 * (phi_star > 0.6) * dm, False
        return fp_true(phi_run) + s["fp"] * (phi_run > 0.6) - fp_true(phi_star) - r["fp"] * (phi_star > 0.6), False
    if quantity in ("K_P", "G_P"):
        if meas_knob:   # same state, read at a phi off by dm: minus the slope times dm (absolute)
            return -(0.8 if quantity == "K_P" else 0.3) * dm, False
        inj = "k" if quantity == "K_P" else "g"
        return (1 + s[inj]) / (1 + r[inj]) - 1, True
    raise KeyError(quantity)


class AccuracyTool(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.db = build(os.path.join(cls.tmp.name, "results.sqlite"))
        cls.fig = os.path.join(cls.tmp.name, "figs", "accuracy")
        cls.proc = subprocess.run([sys.executable, os.path.join(TOOLS, "accuracy"), cls.db, "--figure", cls.fig,
                                  "--dpi", "60"], capture_output=True, text=True, timeout=300)
        con = sqlite3.connect(cls.db)
        cls.rows = con.execute("SELECT knob, value, reference, job_id, ref_job_id, quantity, phi, error, uncertainty, "
                               "rel_error, rel_uncertainty, wall_seconds FROM accuracy").fetchall()
        con.close()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def by(self, run_name, quantity, phi):
        jid = f"c-{run_name}"
        got = [r for r in self.rows if r[3] == jid and r[5] == quantity and r[6] == phi]
        if run_name in ("pts1e4", "sobol"):   # on the base's compaction: tell them apart by value
            label = "1e+04" if run_name == "pts1e4" else "sobol"
            got = [r for r in self.rows if r[1] == label and r[5] == quantity and r[6] == phi]
        return got

    def test_the_tool_exits_cleanly_and_prints_the_table(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        for knob in ("protocol.dt", "protocol.schedule", "protocol.skin", "measure.phi_points",
                     "measure.phi_sampler"):
            self.assertIn(knob, self.proc.stdout)
        self.assertIn("stored in table accuracy", self.proc.stdout)

    def test_references_follow_the_rules(self):
        refs = {r[0]: set() for r in self.rows}
        for r in self.rows:
            refs[r[0]].add(r[4])
        self.assertEqual(refs["protocol.dt"], {"c-dt0.025"})         # smallest dt
        self.assertEqual(refs["protocol.skin"], {"c-skin1"})         # largest skin
        self.assertEqual(refs["protocol.schedule"], {"c-rate1e-6"})  # slowest at every phi
        # both measurement knobs: the most points on the same compaction
        for knob in ("measure.phi_points", "measure.phi_sampler"):
            self.assertEqual({r[2] for r in self.rows if r[0] == knob}, {"1e+07" if knob.endswith("points")
                                                                         else "measure.phi_points=1e+07"})

    def test_injected_errors_are_recovered_within_their_uncertainty(self):
        ref_of = {"dt0.05": "dt0.025", "dt0.2": "dt0.025", "skin0.1": "skin1", "rate1e-3": "rate1e-6",
                  "pts1e4": "pts1e7", "sobol": "pts1e7"}
        checked = 0
        for name, ref in ref_of.items():
            for q in ("P", "phi", "frac_plastic", "K_P", "G_P"):
                for t in TARGETS:
                    got = self.by(name, q, t)
                    self.assertEqual(len(got), 1, f"{name} {q} {t}: {got}")
                    r = got[0]
                    want, rel = expected(name, ref, q, t)
                    err, sig = (r[9], r[10]) if rel else (r[7], r[8])
                    bias = 2e-4 if q == "P" else 0.0
                    self.assertIsNotNone(sig, f"{name} {q} {t}: no uncertainty")
                    self.assertLessEqual(abs(err - want), 4 * sig + bias,
                                         f"{name} {q} at phi {t}: got {err:.5g} +- {sig:.2g}, injected {want:.5g}")
                    if abs(want) > 1e-12:
                        # the error bar is small enough to see the injected error
                        self.assertLess(3 * sig, abs(want) + 1e-12, f"{name} {q} at {t}: sigma {sig:.2g} too large "
                                        f"to resolve {want:.3g}")
                    checked += 1
        self.assertEqual(checked, len(ref_of) * 5 * len(TARGETS))

    def test_wall_time_is_the_compaction_plus_its_measurements(self):
        for name in ("dt0.2", "rate1e-3", "skin0.1"):
            got = self.by(name, "P", TARGETS[0])[0]
            self.assertAlmostEqual(got[11], spec(name)["wall"], delta=1e-9)

    def test_a_run_without_injected_error_is_consistent_with_zero(self):
        # skin 0.1 against skin 1: only P was injected; phi, frac_plastic, K_P and G_P must be
        # within 4 of their standard errors of zero (the same band as above)
        for q in ("phi", "frac_plastic", "K_P", "G_P"):
            for t in TARGETS:
                r = self.by("skin0.1", q, t)[0]
                err, sig = (r[9], r[10]) if q in ("K_P", "G_P") else (r[7], r[8])
                self.assertLessEqual(abs(err), 4 * sig + 1e-15, f"skin0.1 {q} {t}: {err} +- {sig}")

    def test_the_figure_exists_in_png_and_pdf_and_is_not_blank(self):
        png, pdf = self.fig + ".png", self.fig + ".pdf"
        self.assertTrue(os.path.isfile(png), self.proc.stdout + self.proc.stderr)
        with open(pdf, "rb") as f:
            self.assertEqual(f.read(5), b"%PDF-")
        img = mpimg.imread(png)
        grey = img[..., :3].mean(axis=2) if img.ndim == 3 else img
        self.assertGreater(float(grey.var()), MIN_VARIANCE)

    def test_a_second_run_replaces_the_rows(self):
        n = len(self.rows)
        again = subprocess.run([sys.executable, os.path.join(TOOLS, "accuracy"), self.db, "--figure", self.fig,
                                "--dpi", "40"], capture_output=True, text=True, timeout=300)
        self.assertEqual(again.returncode, 0, again.stderr)
        con = sqlite3.connect(self.db)
        self.assertEqual(con.execute("SELECT COUNT(*) FROM accuracy").fetchone()[0], n)
        con.close()

    def test_the_scatter_of_equivalent_runs_is_their_rms_difference_from_the_base(self):
        # skin 0.1 as the one "equivalent" run: its P differs from the base's by the
        # injected (1 - 0.03) / (1 + 0.02) - 1 = -4.9% at every phi (the scatter is an rms, so +4.9%)
        db = os.path.join(self.tmp.name, "replica.sqlite")
        build(db)
        r = subprocess.run([sys.executable, os.path.join(TOOLS, "accuracy"), db, "--figure",
                            os.path.join(self.tmp.name, "rep"), "--dpi", "40", "--replica", "protocol.skin=0.1"],
                           capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("scatter: rms of 1 equivalent run(s) minus the base", r.stdout)
        con = sqlite3.connect(db)
        rows = con.execute("SELECT phi, rel_error FROM accuracy WHERE knob = 'scatter' AND quantity = 'P'").fetchall()
        reps = con.execute("SELECT phi, rel_error, rel_uncertainty FROM accuracy WHERE knob = 'replica:protocol.skin' "
                           "AND quantity = 'P'").fetchall()
        con.close()
        self.assertEqual(sorted(p for p, _ in rows), TARGETS)
        want = abs(0.97 / 1.02 - 1)
        for (p, v), (_, e, s) in zip(sorted(rows), sorted(reps)):
            self.assertAlmostEqual(v, abs(e), delta=1e-12)          # one run: the rms is its |difference|
            self.assertLessEqual(abs(v - want), 4 * s + 2e-4, p)    # the band of the recovery test

    def test_a_missing_database_is_exit_status_2(self):
        r = subprocess.run([sys.executable, os.path.join(TOOLS, "accuracy"), os.path.join(self.tmp.name, "no.sqlite")],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2)


class Parameters(unittest.TestCase):
    def test_a_compaction_s_parameters_flatten_into_its_knobs(self):
        flat = accuracy.flatten(json.loads(json.dumps(compaction_params(0.1, 0.3, 1e-5))))
        self.assertEqual(flat["protocol.dt"], 0.1)
        self.assertEqual(flat["protocol.skin"], 0.3)
        self.assertEqual(flat["protocol.thermo_every"], 100)
        self.assertEqual(flat["model.eps_p"], 0.05)
        self.assertEqual(flat["effects"], ("bonds", "plasticity", "contacts", "contact_cubic", "damping"))
        seg = dict(flat["protocol.schedule"][0])
        self.assertEqual(seg["rate"], 1e-5)
        self.assertEqual(seg["until_strain"], math.inf)
        self.assertIsNone(seg["until_phi"])

    def test_schedules_are_labelled_by_what_differs(self):
        s1 = accuracy.flatten(json.loads(
            '{"schedule": [{"rate": 0.0001, "until_strain": 0.03, "until_phi": null}, '
            '{"rate": 1e-05, "until_strain": 1e999, "until_phi": null}]}'))["schedule"]
        s2 = accuracy.flatten(json.loads(
            '{"schedule": [{"rate": 0.0001, "until_strain": 0.03, "until_phi": null}, '
            '{"rate": 1e-06, "until_strain": 1e999, "until_phi": 0.56}]}'))["schedule"]
        self.assertEqual(accuracy.schedule_label(s1), "1e-4>e0.03 1e-5")
        self.assertEqual(accuracy.value_label("protocol.schedule", s2, [s1, s2]), "...1e-6>phi0.56")

    def test_adaptive_segments_are_labelled_by_their_inertial_number_and_bounds(self):
        s = accuracy.flatten(json.loads(
            '{"schedule": [{"rate": 0.0001, "until_strain": 0.03, "until_phi": null}, '
            '{"rate": null, "until_strain": 1e999, "until_phi": null, "inertial_number": 0.0001, '
            '"rate_min": 1e-07, "rate_max": 0.0001, "max_factor": 1.25}]}'))["schedule"]
        self.assertEqual(accuracy.schedule_label(s), "1e-4>e0.03 I1e-4[1e-7,1e-4]")

    def test_ramps_are_told_apart_in_the_figure_by_their_first_rate(self):
        def run(label):
            return accuracy.Run("c", None, None, {}, None, 0.0, knob="protocol.schedule", label=label)
        self.assertEqual(accuracy.short_label(run("...1e-9+e1e-05 1e-8+e0.0001 1e-7+e0.001 1e-6")), "ramp 1e-9")
        self.assertEqual(accuracy.short_label(run("...1e-8+e0.0001 1e-6")), "ramp 1e-8")
        self.assertEqual(accuracy.short_label(run("...1e-6>phi0.56")), "...1e-6>phi~")

    def test_jobs_of_a_schema_3_database_are_skipped_with_a_note(self):
        con = sqlite3.connect(":memory:")
        with open(SCHEMA) as f:
            con.executescript(f.read())
        con.execute("INSERT INTO campaigns (id, name, file, spec) VALUES (1, 'acc', 'acc.yaml', '')")
        con.execute("INSERT INTO jobs (id, campaign_id, kind, params, status) "
                    "VALUES ('old', 1, 'compact', '{\"canonical\": \"gp-compaction-v1{seed=1}\", \"variant\": 0}', 'done')")
        runs, notes = accuracy.load_runs(con)
        self.assertEqual(runs, [])
        self.assertTrue(any("old" in n and "schema 3" in n for n in notes), notes)


if __name__ == "__main__":
    unittest.main()
