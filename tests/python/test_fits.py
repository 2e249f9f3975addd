"""The analysis recovers phi_c, phi*, beta and the decay slope from synthetic
curves built with known values and 1% relative noise (tests/python/synthetic.py).

Where the tolerances come from (noise sigma = 1% of P, i.e. 0.0043 in log10):
- phi_c: a phi_c off by delta bends the local log-slope by 3/2 delta / x, so
  the slope test (tol 0.15 = 10%) fails below x = 10 delta; the widest range
  therefore pins delta to below a tenth of the smallest usable x (3e-4 here),
  plus the slope noise over a 0.3-decade window (~0.03, well inside tol):
  tolerance 1e-4 (a third of the smallest x).
- phi*: near R = 0.9 the ratio falls by ~0.6 per decade of x, so 1% noise
  moves the crossing by ~0.02 decades (4%); the confirmation rule can skip a
  point (0.016 decades) or two: tolerance 15% in phi* - phi_c.
- beta: a shift delta of a curve in log u changes log R by ~0.5 delta in the
  decay; with ~40 decay points per curve the noise fixes delta to ~0.001
  decades, and curves 0.3-1 decade apart in log eps_p turn that into
  ~0.005 in beta. Tolerance 0.03 (6x), also covering the interpolation bias.
- decay slope: the crossover (1 + (u/u0)^4)^(-1/8) has a local slope within
  2% of -1/2 where R <= 0.6 (the fit region), standard error ~0.001:
  tolerance 0.02.
"""
import os
import sys
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
sys.path.insert(0, HERE)

import synthetic as syn  # noqa: E402
from grainpress_analysis import fits  # noqa: E402


def curves(seed, noise=0.01):
    rng = np.random.default_rng(seed)
    phi = syn.phi_grid()
    pe = syn.pressure(phi, 1.0, rng, noise)
    return phi, pe, {e: syn.pressure(phi, e, rng, noise) for e in syn.EPS_P[1:]}


class PhiC(unittest.TestCase):
    def test_phi_c_is_recovered_from_the_three_halves_law_with_noise(self):
        for seed in (1, 2, 3):
            phi, pe, _ = curves(seed)
            f = fits.fit_phi_c(phi, pe)
            self.assertIsNotNone(f)
            self.assertAlmostEqual(f.phi_c, syn.PHI_C, delta=1e-4, msg=f"seed {seed}")
            # the range starts at the smallest data point and ends where the curve steepens
            self.assertLess(f.x_lo, 1e-3)
            self.assertGreater(f.x_hi, 0.03)
            self.assertLess(f.x_hi, syn.X_BREAK)
            self.assertGreater(f.decades, 2.0)

    def test_a_shifted_phi_c_shortens_the_range(self):
        phi, pe, _ = curves(4)
        best = fits.fit_phi_c(phi, pe)
        # the same data shifted by +0.01 in phi: phi_c moves with it
        moved = fits.fit_phi_c(phi + 0.01, pe)
        self.assertAlmostEqual(moved.phi_c - best.phi_c, 0.01, delta=1e-4)

    def test_too_few_points_give_no_fit(self):
        self.assertIsNone(fits.fit_phi_c([0.6, 0.61, 0.62], [1e-3, 2e-3, 3e-3]))

    def test_local_log_slope_of_a_power_law_is_its_exponent(self):
        lx = np.linspace(-3, 0, 50)
        s = fits.local_log_slope(lx, 1.5 * lx + 0.2, 0.2)
        self.assertTrue(np.allclose(s, 1.5, atol=1e-10))  # round-off of the cumulative sums


class Onset(unittest.TestCase):
    def test_phi_star_matches_the_closed_form_crossing(self):
        phi, pe, P = curves(5)
        el = fits.elastic_spline(phi, pe)
        thr = 0.9
        for e, p in P.items():
            x, r = fits.pressure_ratio(phi, p, el, syn.PHI_C)
            xs = fits.first_drop_below(x, r, thr)
            # (1 + (u/U0)^M)^(DECAY/M) = thr  =>  u* = U0 (thr^(M/DECAY) - 1)^(1/M)
            want = e ** syn.BETA * syn.U0 * (thr ** (syn.M / syn.DECAY) - 1) ** (1 / syn.M)
            self.assertAlmostEqual(xs / want, 1.0, delta=0.15, msg=f"eps_p {e}")

    def test_never_dropping_curve_has_no_phi_star(self):
        self.assertIsNone(fits.first_drop_below([1, 2, 3], [1.0, 0.95, 0.99], 0.9))

    def test_a_single_noisy_dip_is_not_the_onset(self):
        x = np.arange(1, 8, dtype=float)
        r = np.array([1.0, 0.85, 1.0, 0.95, 0.8, 0.7, 0.6])
        # crossing between (4, 0.95) and (5, 0.8): a third of the way, in log x
        want = 10 ** (np.log10(4) + (0.05 / 0.15) * (np.log10(5) - np.log10(4)))
        self.assertAlmostEqual(fits.first_drop_below(x, r, 0.9), want, places=12)

    def test_elastic_ratio_is_one_and_points_near_jamming_are_left_out(self):
        phi, pe, _ = curves(6)
        x, r = fits.pressure_ratio(phi, pe, fits.elastic_spline(phi, pe), syn.PHI_C)
        self.assertTrue(np.allclose(r, 1.0, atol=1e-12))
        self.assertGreaterEqual(x.min(), 2e-3)


class CollapseAndDecay(unittest.TestCase):
    def ratio_curves(self, seed):
        phi, pe, P = curves(seed)
        el = fits.elastic_spline(phi, pe)
        return [(e,) + fits.pressure_ratio(phi, p, el, syn.PHI_C) for e, p in P.items()]

    def test_beta_is_recovered_and_its_uncertainty_is_honest(self):
        for seed in (7, 8):
            c = fits.fit_collapse(self.ratio_curves(seed))
            self.assertAlmostEqual(c.beta, syn.BETA, delta=0.03, msg=f"seed {seed}")
            self.assertGreater(c.beta_err, 0)
            self.assertLess(c.beta_err, 0.03)
            # residual of the collapse is the noise: sqrt(2) sigma in log10 for a difference of two curves
            self.assertLess(c.residual, 3 * np.sqrt(2) * 0.01 / np.log(10))

    def test_bootstrap_uncertainty_is_of_the_same_order(self):
        c = fits.fit_collapse(self.ratio_curves(9), n_boot=8)
        self.assertAlmostEqual(c.beta, syn.BETA, delta=0.03)
        self.assertTrue(0 < c.beta_err < 0.03)

    def test_a_different_beta_is_found_when_the_data_has_it(self):
        rng = np.random.default_rng(10)
        x = np.logspace(-2.7, -0.4, 120)
        cs = [(e, x, syn.ratio(x, e, beta=0.8) * (1 + 0.01 * rng.standard_normal(x.size))) for e in syn.EPS_P[1:]]
        self.assertAlmostEqual(fits.fit_collapse(cs).beta, 0.8, delta=0.03)

    def test_fraction_plastic_collapses_with_the_same_beta(self):
        rng = np.random.default_rng(11)
        x = np.logspace(-2.7, -0.4, 120)
        cs = [(e, x, syn.frac_plastic(x, e) * (1 + 0.02 * rng.standard_normal(x.size))) for e in syn.EPS_P[1:]]
        self.assertAlmostEqual(fits.fit_collapse(cs).beta, syn.BETA, delta=0.03)

    def test_decay_slope_is_minus_one_half(self):
        cs = self.ratio_curves(12)
        d = fits.fit_decay(cs, syn.BETA)
        self.assertAlmostEqual(d.slope, syn.DECAY, delta=0.02)
        self.assertLess(d.slope_err, 0.01)

    def test_one_curve_cannot_be_collapsed(self):
        self.assertIsNone(fits.fit_collapse(self.ratio_curves(13)[:1]))


if __name__ == "__main__":
    unittest.main()
