"""The paper's numbers from a results database: phi_c, phi*(eps_p), beta (pressure
and fraction-plastic collapses), the decay slope after onset. Used by
tools/analyse (table, stored back in the `analysis` table) and tools/plot
(phi_c and beta for the axes and guides)."""
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from . import PAPER_BETA, PAPER_DECAY_SLOPE, PAPER_PHI_C, fits, queries

X_MIN = 2e-3  # phi - phi_c below which P/P_elastic is not compared (the paper, Sec. III C)

# The same statement, character for character, is in schemas/results.sql
# (between its "analysis table: begin/end" lines), so a database made by
# `grainpress run` has the table already: change both together
# (tests/test_plan_cost.cpp compares them).
ANALYSIS_SCHEMA = """
CREATE TABLE IF NOT EXISTS analysis (
  campaign    TEXT NOT NULL,     -- campaign name, or '*' for every job in the database
  quantity    TEXT NOT NULL,     -- phi_c, phi_star, beta_onset, beta_pressure, beta_frac_plastic, decay_slope
  eps_p       REAL,              -- yield strain the row is about; NULL for quantities of the whole study
  value       REAL,              -- the number (dimensionless)
  uncertainty REAL,              -- its uncertainty, see method
  range_lo    REAL,              -- range it was fitted on (phi - phi_c, phi, or u; see method)
  range_hi    REAL,
  residual    REAL,              -- rms residual of the fit (log10 units for collapses and slopes)
  n_points    INTEGER,           -- data points used
  paper_value REAL,              -- the paper's value, NULL if it gives none
  method      TEXT NOT NULL,     -- how value, uncertainty and range were obtained
  created     TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
"""

COLUMNS = ("campaign", "quantity", "eps_p", "value", "uncertainty", "range_lo", "range_hi",
           "residual", "n_points", "paper_value", "method")


@dataclass
class Options:
    threshold: float = 0.9        # phi*: first P/P_elastic below this
    slope_tol: float = 0.15       # phi_c: |local log-slope - 3/2| allowed
    half_width: float = 0.15      # phi_c: local slope window, +- decades
    decay_max_ratio: float = 0.6  # decay slope: points with P/P_elastic at most this
    n_boot: int = 0               # collapse uncertainty: bootstrap resamples (0: curvature)
    x_min: float = X_MIN


@dataclass
class Results:
    campaign: Optional[str]
    notes: List[str] = field(default_factory=list)   # why something was not computed
    elastic_eps_p: Optional[float] = None
    phi_c_fit: Optional[fits.PhiCFit] = None
    ratio_curves: List[Tuple[float, np.ndarray, np.ndarray]] = field(default_factory=list)  # incl. elastic
    phi_star: Dict[float, float] = field(default_factory=dict)
    beta_onset: Optional[fits.PowerFit] = None
    collapse_pressure: Optional[fits.Collapse] = None
    collapse_frac: Optional[fits.Collapse] = None
    decay: Optional[fits.PowerFit] = None
    decay_per_eps: Dict[float, fits.PowerFit] = field(default_factory=dict)
    rows: List[tuple] = field(default_factory=list)

    @property
    def phi_c(self) -> float:
        return self.phi_c_fit.phi_c if self.phi_c_fit else PAPER_PHI_C

    @property
    def beta(self) -> float:
        return self.collapse_pressure.beta if self.collapse_pressure else PAPER_BETA


def _nan(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def analyse(con, campaign: Optional[str] = None, opt: Options = Options()) -> Results:
    res = Results(campaign)
    name = campaign or "*"

    def row(quantity, eps_p, value, unc, lo, hi, resid, n, paper, method):
        res.rows.append((name, quantity, eps_p, _nan(value), _nan(unc), _nan(lo), _nan(hi),
                         _nan(resid), n, paper, method))

    P = queries.pressure_curves(con, campaign)
    if not P:
        res.notes.append("no pressure against phi (pressure_vs_phi is empty): nothing to analyse")
        return res
    eps_all = sorted(P, reverse=True)
    res.elastic_eps_p = 1.0 if 1.0 in P else eps_all[0]
    if res.elastic_eps_p != 1.0:
        res.notes.append(f"no eps_p = 1.0 curve: the elastic limit is taken as eps_p = {res.elastic_eps_p:g}")
    phi_e, p_e = P[res.elastic_eps_p]

    # phi_c from the elastic curve
    res.phi_c_fit = fits.fit_phi_c(phi_e, p_e, tol=opt.slope_tol, half_width=opt.half_width)
    if res.phi_c_fit is None:
        res.notes.append("phi_c: too few points with P > 0 on the elastic curve; the paper's 0.5992 is used")
    else:
        f = res.phi_c_fit
        row("phi_c", None, f.phi_c, f.phi_c_err, f.x_lo, f.x_hi, None, f.n_points, PAPER_PHI_C,
            f"widest range of phi - phi_c (range_lo..range_hi, {f.decades:.2f} decades) where the local "
            f"log-slope of P (+-{opt.half_width:g} decades) is within {f.tol:g} of 3/2, elastic curve "
            f"eps_p = {res.elastic_eps_p:g}; uncertainty: half-width of the phi_c giving >= 95% of that range")
    phi_c = res.phi_c

    # P / P_elastic and phi*
    spline = fits.elastic_spline(phi_e, p_e)
    for e in eps_all:
        x, r = fits.pressure_ratio(*P[e], spline, phi_c, x_min=opt.x_min)
        res.ratio_curves.append((e, x, r))
        if e == res.elastic_eps_p or x.size < 2:
            continue
        xs = fits.first_drop_below(x, r, opt.threshold)
        if xs is None:
            res.notes.append(f"phi*(eps_p = {e:g}): P/P_elastic never drops below {opt.threshold:g}")
            continue
        res.phi_star[e] = phi_c + xs
        k = int(np.searchsorted(x, xs))
        lo, hi = x[max(k - 1, 0)], x[min(k, x.size - 1)]
        row("phi_star", e, phi_c + xs, 0.5 * (hi - lo), phi_c + lo, phi_c + hi, None, int(x.size), None,
            f"first phi with P/P_elastic < {opt.threshold:g} (and the next 2 points too), interpolated in "
            f"log(phi - phi_c); uncertainty: half the gap between the bracketing points (range)")
    if len(res.phi_star) >= 2:
        es = np.array(sorted(res.phi_star))
        fit = fits.fit_power(es, np.array([res.phi_star[e] - phi_c for e in es]))
        if fit:
            res.beta_onset = fit
            row("beta_onset", None, fit.slope, fit.slope_err, fit.u_lo, fit.u_hi, None, fit.n_points,
                PAPER_BETA, "slope of log(phi* - phi_c) against log eps_p (range: eps_p); uncertainty: "
                "standard error of the least-squares slope")

    # collapses
    plastic = [(e, x, r) for e, x, r in res.ratio_curves if e != res.elastic_eps_p and x.size >= 2]
    method_tail = ("spread = overlap-weighted mean squared log10 difference between every pair of curves "
                   "against log10((phi - phi_c) eps_p^-beta); residual = its square root at the minimum")
    res.collapse_pressure = fits.fit_collapse(plastic, n_boot=opt.n_boot)
    if res.collapse_pressure:
        c = res.collapse_pressure
        row("beta_pressure", None, c.beta, c.beta_err, None, None, c.residual, c.n_points, PAPER_BETA,
            f"beta minimising the spread of P/P_elastic (phi - phi_c >= {opt.x_min:g}); {method_tail}; "
            f"uncertainty: {c.method}")
    else:
        res.notes.append("beta (pressure): fewer than two overlapping plastic P/P_elastic curves")

    F = queries.frac_plastic_curves(con, campaign)
    fcurves = []
    for e, (phi, fr) in F.items():
        x, y = fits.clean_curve(phi - phi_c, fr)
        ok = (x >= opt.x_min) & (y > 0)
        if ok.sum() >= 2:
            fcurves.append((e, x[ok], y[ok]))
    res.collapse_frac = fits.fit_collapse(fcurves, n_boot=opt.n_boot)
    if res.collapse_frac:
        c = res.collapse_frac
        row("beta_frac_plastic", None, c.beta, c.beta_err, None, None, c.residual, c.n_points, PAPER_BETA,
            f"beta minimising the spread of the fraction of plastic bonds (> 0, phi - phi_c >= {opt.x_min:g}); "
            f"{method_tail}; uncertainty: {c.method}. The paper: the onsets coalesce, possibly at a smaller beta")
    else:
        res.notes.append("beta (fraction plastic): fewer than two overlapping curves with plastic bonds")

    # decay after onset
    beta = res.beta
    res.decay = fits.fit_decay(plastic, beta, opt.decay_max_ratio)
    how = (f"least-squares slope of log10(P/P_elastic) against log10((phi - phi_c) eps_p^-beta), beta = {beta:.3g}, "
           f"points with P/P_elastic <= {opt.decay_max_ratio:g} (range: u); uncertainty: standard error")
    if res.decay:
        d = res.decay
        row("decay_slope", None, d.slope, d.slope_err, d.u_lo, d.u_hi, None, d.n_points, PAPER_DECAY_SLOPE,
            "all eps_p pooled: " + how)
    else:
        res.notes.append(f"decay slope: too few points with P/P_elastic <= {opt.decay_max_ratio:g}")
    for e, x, r in plastic:
        d = fits.fit_decay([(e, x, r)], beta, opt.decay_max_ratio)
        if d:
            res.decay_per_eps[e] = d
            row("decay_slope", e, d.slope, d.slope_err, d.u_lo, d.u_hi, None, d.n_points, PAPER_DECAY_SLOPE, how)
    return res


def store(con, res: Results) -> int:
    """Replaces the campaign's rows of the `analysis` table (created if absent) in one transaction."""
    name = res.campaign or "*"
    with con:
        con.executescript(ANALYSIS_SCHEMA)
        con.execute("DELETE FROM analysis WHERE campaign = ?", (name,))
        con.executemany(f"INSERT INTO analysis ({', '.join(COLUMNS)}) VALUES ({', '.join('?' * len(COLUMNS))})",
                        res.rows)
    return len(res.rows)


def format_table(res: Results) -> str:
    """The rows as an aligned text table (the method column left out; it is in the database)."""
    head = ("quantity", "eps_p", "value", "uncertainty", "range_lo", "range_hi", "residual", "n", "paper")

    def fmt(v, digits=5):
        if v is None:
            return "-"
        if isinstance(v, int):
            return str(v)
        return f"{v:.{digits}g}"
    lines = [[r[1], fmt(r[2], 3), fmt(r[3]), fmt(r[4], 2), fmt(r[5], 4), fmt(r[6], 4), fmt(r[7], 3), fmt(r[8]),
              fmt(r[9], 4)] for r in res.rows]
    widths = [max(len(h), *(len(l[i]) for l in lines)) if lines else len(h) for i, h in enumerate(head)]
    out = ["  ".join(h.ljust(w) for h, w in zip(head, widths))]
    out.append("  ".join("-" * w for w in widths))
    out += ["  ".join(c.ljust(w) for c, w in zip(l, widths)) for l in lines]
    return "\n".join(out)
