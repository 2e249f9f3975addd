"""Accuracy study, part 2 of 3: comparing the runs (the definitions are in
accuracy.py): each group's base and knobs, the smoothed phi axis, the
reference of each knob and the errors against it."""
import math
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from .accuracy_runs import Run, load_runs, value_label

QUANTITIES = ("P", "phi", "frac_plastic", "K_P", "G_P")
RELATIVE = {"P", "K_P", "G_P"}
MEASUREMENT_KNOBS = ("measure.phi_points", "measure.phi_sampler")
TRACKING_POINTS = 20000   # campaign/run/jobs.hpp: points of the time-series rows' phi

# ---------------------------------------------------------------- knobs


def find_base(runs: List[Run]) -> Run:
    zero = [r for r in runs if r.variant == 0]
    if len(zero) == 1:
        return zero[0]
    keys = set().union(*(r.params.keys() for r in runs))
    mode = {k: Counter(r.params.get(k) for r in runs).most_common(1)[0][0] for k in keys}
    return max(runs, key=lambda r: sum(r.params.get(k) == mode[k] for k in keys))


def assign_knobs(runs: List[Run], notes: List[str]) -> Tuple[Run, Dict[str, List[Run]]]:
    """The base of a group and {knob: [runs incl. the base]}."""
    base = find_base(runs)
    knobs = defaultdict(list)
    for r in runs:
        if r is base:
            continue
        diff = [k for k in set(r.params) | set(base.params) if r.params.get(k) != base.params.get(k)]
        if len(diff) == 1:
            r.knob = diff[0]
            knobs[diff[0]].append(r)
        else:
            notes.append(f"compaction {r.compact_id}: differs from the base in {len(diff)} parameters "
                         f"({', '.join(sorted(diff)[:4])}), left out")
    for k, rs in knobs.items():
        rs.append(base)
        vals = [r.params.get(k) for r in rs]
        for r in rs:
            r_label = value_label(k, r.params.get(k), vals)
            if r is base:
                base.label = base.label or "base"
            else:
                r.label = r_label
    return base, dict(knobs)

# ---------------------------------------------------------------- smoothing


def _local_quadratic(x, y, w, x0, h, known_variance=True):
    """Weighted quadratic fit of y(x) on |x - x0| <= h; value, standard error, n, reduced chi^2.
    known_variance: w are 1/variance (the error is scaled up by chi^2 when above 1); else
    the weights are relative and the residuals give the variance."""
    sel = np.abs(x - x0) <= h
    n = int(sel.sum())
    if n < 4:
        return np.nan, np.nan, n, np.nan
    dx = (x[sel] - x0) / h
    A = np.vstack([np.ones(n), dx, dx * dx]).T
    ws = w[sel]
    Aw = A * np.sqrt(ws)[:, None]
    yw = y[sel] * np.sqrt(ws)
    try:
        cov = np.linalg.inv(Aw.T @ Aw)
    except np.linalg.LinAlgError:
        return np.nan, np.nan, n, np.nan
    c = cov @ (Aw.T @ yw)
    res = yw - Aw @ c
    chi2 = float(res @ res) / max(n - 3, 1)
    scale = max(chi2, 1.0) if known_variance else chi2
    return float(c[0]), float(math.sqrt(cov[0, 0] * scale)), n, chi2


class PhiAxis:
    """phi(strain) of one compaction, smoothed: ln(phi) - 3 strain is the grains'
    volume over the initial box, nearly constant, so the local quadratic has
    little curvature to follow. Rows weighted by their binomial variance with
    TRACKING_POINTS points, measurements by phi_err."""

    def __init__(self, ts: np.ndarray, meas: Dict[float, tuple], min_rows=60, min_half_width=0.01):
        ok = np.isfinite(ts[:, 3]) & (ts[:, 3] > 0) & (ts[:, 3] < 1)
        e, phi = ts[ok, 2], ts[ok, 3]
        var = phi * (1 - phi) / TRACKING_POINTS / phi ** 2   # of ln(phi)
        xs, ys, ws = [e], [np.log(phi) - 3 * e], [1 / var]
        for t, m in meas.items():
            if np.isfinite(m[1]) and np.isfinite(m[2]) and np.isfinite(m[3]) and m[3] > 0:
                xs.append([m[1]]), ys.append([math.log(m[2]) - 3 * m[1]]), ws.append([(m[2] / m[3]) ** 2])
        self.x = np.concatenate(xs)
        self.y = np.concatenate(ys)
        self.w = np.concatenate(ws)
        order = np.argsort(self.x)
        self.x, self.y, self.w = self.x[order], self.y[order], self.w[order]
        self.rows_x = e
        self.min_rows = min_rows
        self.h0 = min_half_width
        self.lo, self.hi = (float(e.min()), float(e.max())) if len(e) else (np.nan, np.nan)
        # raw phi of the rows, for the inverse's bracket
        self.grid = np.linspace(self.lo, self.hi, 400) if len(e) > 1 else np.array([])
        self._grid_phi = np.array([self.phi(g)[0] for g in self.grid]) if len(self.grid) else np.array([])

    def _h(self, x0):
        d = np.abs(self.rows_x - x0)
        k = min(self.min_rows, len(d)) - 1
        return max(self.h0, float(np.partition(d, k)[k]) if k >= 0 else self.h0)

    def phi(self, strain: float) -> Tuple[float, float]:
        """Smoothed phi at a strain and its standard error."""
        v, s, _, _ = _local_quadratic(self.x, self.y, self.w, strain, self._h(strain))
        if not np.isfinite(v):
            return np.nan, np.nan
        p = math.exp(v + 3 * strain)
        return p, p * s

    def strain_at(self, phi_target: float) -> float:
        """The smallest strain where the smoothed phi reaches phi_target (NaN if never)."""
        g, gp = self.grid, self._grid_phi
        if len(g) < 2 or not np.isfinite(gp).any() or np.nanmax(gp) < phi_target or np.nanmin(gp) > phi_target:
            return np.nan
        i = int(np.argmax(gp >= phi_target))
        if i == 0:
            return float(g[0])
        a, b = float(g[i - 1]), float(g[i])
        for _ in range(30):   # bisection on the smooth curve
            mid = 0.5 * (a + b)
            if self.phi(mid)[0] >= phi_target:
                b = mid
            else:
                a = mid
        return 0.5 * (a + b)


def row_value(ts: np.ndarray, col: int, strain: float, n_rows=9) -> Tuple[float, float]:
    """Column col of the time series at a strain: local quadratic over the n_rows
    nearest rows, and the standard error from its residuals."""
    e = ts[:, 2]
    if len(e) == 0 or strain < e.min() or strain > e.max():
        return np.nan, np.nan
    d = np.abs(e - strain)
    k = min(n_rows, len(e)) - 1
    h = max(float(np.partition(d, k)[k]), 1e-12)
    y = ts[:, col]
    v, s, n, chi2 = _local_quadratic(e, y, np.ones_like(e), strain, h, known_variance=False)
    if not np.isfinite(v):
        return float(np.interp(strain, e, y)), np.nan
    return v, s


def realized_rate(ts: np.ndarray, strain: float) -> float:
    """d(strain)/d(time) between the rows around a strain (1/tau)."""
    e, t = ts[:, 2], ts[:, 1]
    i = int(np.searchsorted(e, strain))
    i = min(max(i, 1), len(e) - 1)
    dt = t[i] - t[i - 1]
    return float((e[i] - e[i - 1]) / dt) if dt > 0 else np.nan

# ---------------------------------------------------------------- comparison


@dataclass
class Comparison:
    knob: str
    run: Run
    ref: Run
    quantity: str
    phi: float
    run_value: float
    ref_value: float
    error: float
    uncertainty: float
    method: str

    @property
    def relative(self) -> bool:
        return self.quantity in RELATIVE

    @property
    def rel_error(self):
        if not self.relative or not np.isfinite(self.ref_value) or self.ref_value == 0:
            return None
        return self.error / self.ref_value

    @property
    def rel_uncertainty(self):
        if not self.relative or not np.isfinite(self.ref_value) or self.ref_value == 0:
            return None
        return self.uncertainty / abs(self.ref_value)

    @property
    def shown(self):
        """(error, uncertainty) in the units the table prints: relative for P, K_P, G_P."""
        if self.relative:
            return self.rel_error, self.rel_uncertainty
        return self.error, self.uncertainty


def _q(a, b):
    return math.sqrt(a * a + b * b) if np.isfinite(a) and np.isfinite(b) else (a if np.isfinite(a) else b)


def _slope(ref: Run, col: int, phi_at: float) -> float:
    """d(value)/d(phi) of a measurements column along the reference's targets, at phi_at."""
    pts = sorted((m[2], m[col]) for m in ref.meas.values() if np.isfinite(m[2]) and np.isfinite(m[col]))
    if len(pts) < 2:
        return np.nan
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    i = int(np.clip(np.searchsorted(x, phi_at), 1, len(x) - 1))
    return float((y[i] - y[i - 1]) / (x[i] - x[i - 1]))


def _ts_slope(ref: Run, col: int, phi_star: float) -> float:
    """d(column)/d(phi) of the reference's time series at phi_star (smoothed axis)."""
    ax = ref.smooth
    e0 = ax.strain_at(phi_star)
    if not np.isfinite(e0):
        return np.nan
    de = 0.004
    lo, hi = max(ax.lo, e0 - de), min(ax.hi, e0 + de)
    (pl, _), (ph, _) = ax.phi(lo), ax.phi(hi)
    (vl, _), (vh, _) = row_value(ref.ts, col, lo), row_value(ref.ts, col, hi)
    return (vh - vl) / (ph - pl) if ph > pl else np.nan


def reference_of(knob: str, runs: List[Run], phi_star: float, group: List[Run] = ()) -> Optional[Run]:
    """The finest run of a knob (module docstring), at phi_star for schedules; group: every
    run of the eps_p and seed (measurement knobs look for the best phi on the same compaction)."""
    vals = [(r, r.params.get(knob)) for r in runs]
    if knob in ("protocol.dt", "protocol.thermo_every"):
        return min(vals, key=lambda rv: rv[1])[0]
    if knob == "protocol.skin":
        return max(vals, key=lambda rv: rv[1])[0]
    if knob in MEASUREMENT_KNOBS:
        def key(r):
            pts = r.params.get("measure.phi_points") or 0
            errs = [m[3] for m in r.meas.values() if np.isfinite(m[3])]
            return (pts, -(np.mean(errs) if errs else np.inf))
        same = [r for r in group if r.compact_id == runs[0].compact_id and r.meas] or runs
        return max(same, key=key)
    if knob == "protocol.schedule":
        cand = []
        for r in runs:
            e = r.smooth.strain_at(phi_star) if r.smooth else np.nan
            if not np.isfinite(e):
                continue
            cand.append((realized_rate(r.ts, e), -float(np.interp(e, r.ts[:, 2], r.ts[:, 1])), r))
        if not cand:
            return None
        slowest = min(c[0] for c in cand)
        tied = [c for c in cand if c[0] <= slowest * 1.01]
        return min(tied, key=lambda c: c[1])[2]
    return next((r for r in runs if r.label == "base"), runs[0])


def compare(knob: str, run: Run, ref: Run, phi_star: float, targets_meas: bool) -> List[Comparison]:
    out = []
    meas_knob = knob in MEASUREMENT_KNOBS
    if not meas_knob:
        # One phi axis: the reference's strain at phi_star.
        e = ref.smooth.strain_at(phi_star)
        if np.isfinite(e) and run.ts is not None and len(run.ts) and e <= run.ts[:, 2].max():
            how = "time series at the strain where the reference's smoothed phi reaches phi"
            # Where that strain is, is known to the smoothed phi's error: the errors read at
            # +- that much strain (dphi/dstrain ~ 3 phi) give the part it adds.
            de = ref.smooth.phi(e)[1] / (3 * phi_star)
            de = de if np.isfinite(de) else 0.0
            for q, col in (("P", 4), ("frac_plastic", 5)):
                (a, sa), (b, sb) = row_value(run.ts, col, e), row_value(ref.ts, col, e)
                if q == "P":
                    def f(x):
                        return row_value(run.ts, col, x)[0] / row_value(ref.ts, col, x)[0] * b - b
                else:
                    def f(x):
                        return row_value(run.ts, col, x)[0] - row_value(ref.ts, col, x)[0]
                s_axis = abs(f(e + de) - f(e - de)) / 2 if de > 0 else 0.0
                out.append(Comparison(knob, run, ref, q, phi_star, a, b, a - b,
                                      _q(_q(sa, sb), s_axis if np.isfinite(s_axis) else 0.0), how))
            (a, sa), (b, sb) = run.smooth.phi(e), ref.smooth.phi(e)
            out.append(Comparison(knob, run, ref, "phi", phi_star, a, b, a - b, _q(sa, sb),
                                  "smoothed time-series phi at the reference's strain for phi"))
    if not targets_meas:
        return out
    mr, mf = run.meas.get(phi_star), ref.meas.get(phi_star)
    if mr is None or mf is None:
        return out
    dphi, sphi = mr[2] - mf[2], _q(mr[3], mf[3])
    if meas_knob:
        out.append(Comparison(knob, run, ref, "phi", phi_star, mr[2], mf[2], dphi, sphi,
                              "measured phi at the target (same state)"))
        for q, col in (("P", 4), ("frac_plastic", 5)):
            s = _ts_slope(ref, col, phi_star)
            b = row_value(ref.ts, col, ref.smooth.strain_at(phi_star))[0]
            out.append(Comparison(knob, run, ref, q, phi_star, b - s * dphi, b, -s * dphi, abs(s) * sphi,
                                  "same state: -(d/dphi along the reference's time series) x phi error"))
    for q, col, ecol in (("K_P", 6, 7), ("G_P", 8, 9)):
        a, sa, b, sb = mr[col], mr[ecol], mf[col], mf[ecol]
        if not (np.isfinite(a) and np.isfinite(b)):
            continue
        s = _slope(ref, col, mf[2])
        s = 0.0 if not np.isfinite(s) else s
        if meas_knob:   # the same state and the same (deterministic) moduli: only phi differs
            out.append(Comparison(knob, run, ref, q, phi_star, b - s * dphi, b, -s * dphi, abs(s) * sphi,
                                  "same state: -(slope between the reference's targets) x phi error"))
            continue
        b_at = b + s * dphi           # the reference moved to the run's measured phi
        out.append(Comparison(knob, run, ref, q, phi_star, a, b_at, a - b_at,
                              math.sqrt(sa ** 2 + sb ** 2 + (s * sphi) ** 2),
                              "measurements at the target; reference moved to the run's measured phi "
                              "along the slope between its targets"))
    return out

# ---------------------------------------------------------------- the whole study


@dataclass
class Result:
    campaign: Optional[str]
    comparisons: List[Comparison] = field(default_factory=list)
    groups: List[Tuple[Run, Dict[str, List[Run]]]] = field(default_factory=list)
    phis: List[float] = field(default_factory=list)
    references: Dict[Tuple[int, str, float], Run] = field(default_factory=dict)
    notes: List[str] = field(default_factory=list)
    tracking_scatter: List[Tuple[str, float, float]] = field(default_factory=list)  # (run, rms, expected)
    replica: List[Comparison] = field(default_factory=list)   # equivalent runs against the base

    def scatter(self, quantity: str, phi: Optional[float] = None) -> Tuple[Optional[float], int]:
        """rms over the replicas of (replica - base), in the units the table shows
        (relative for P, K_P, G_P): the difference to expect between two equivalent
        runs. At one phi, or the largest over phi when phi is None; and how many runs."""
        cs = [c for c in self.replica if c.quantity == quantity and c.shown[0] is not None
              and np.isfinite(c.shown[0])]
        if not cs:
            return None, 0
        at = sorted({c.phi for c in cs}) if phi is None else [phi]
        vals = []
        for p in at:
            e = [c.shown[0] for c in cs if c.phi == p]
            if e:
                vals.append(math.sqrt(float(np.mean(np.square(e)))))
        n = len({id(c.run) for c in cs})
        return (max(vals) if vals else None), n


def analyse(con, campaign=None, phis: Optional[List[float]] = None,
            replicas: Optional[List[Tuple[str, str]]] = None) -> Result:
    """replicas: (knob, value label, or '*' for every value) of runs equivalent to the
    base (values that change nothing systematic, on trajectories that are not the same
    bits): their differences from the base give the scatter between equivalent runs."""
    runs, notes = load_runs(con, campaign)
    res = Result(campaign, notes=notes)
    if not runs:
        res.notes.append("no finished compaction in the database")
        return res
    for r in runs:
        if r.ts is not None and len(r.ts) >= 4:
            r.smooth = PhiAxis(r.ts, r.meas)
    groups = defaultdict(list)
    for r in runs:
        if r.smooth is not None:
            groups[(r.eps_p, r.seed)].append(r)
    for (eps_p, seed), rs in sorted(groups.items(), key=lambda kv: (-(kv[0][0] or 0), kv[0][1] or 0)):
        base, knobs = assign_knobs(rs, res.notes)
        res.groups.append((base, knobs))
        targets = sorted(base.meas) if base.meas else []
        group_phis = sorted(phis) if phis else (targets or base.targets)
        for p in group_phis:
            if p not in res.phis:
                res.phis.append(p)
        for knob, krs in sorted(knobs.items()):
            for p in group_phis:
                ref = reference_of(knob, krs, p, rs)
                if ref is None:
                    res.notes.append(f"{knob}: no run reaches phi {p:g}")
                    continue
                res.references[(id(base), knob, p)] = ref
                for r in krs:
                    if r is ref:
                        continue
                    res.comparisons += compare(knob, r, ref, p, p in targets)
        # The rows' phi noise, measured: rms of the raw phi about the smoothed curve.
        e, phi = base.ts[:, 2], base.ts[:, 3]
        ok = np.isfinite(phi)
        sel = np.linspace(0, ok.sum() - 1, min(200, ok.sum())).astype(int)
        dev = [phi[ok][i] - base.smooth.phi(e[ok][i])[0] for i in sel]
        pm = phi[ok][sel]
        res.tracking_scatter.append((base.compact_id, float(np.sqrt(np.nanmean(np.square(dev)))),
                                     float(np.sqrt(np.mean(pm * (1 - pm) / TRACKING_POINTS)))))
        for rk, rv in replicas or []:
            rep = [r for r in knobs.get(rk, []) if r is not base and (rv == "*" or r.label == rv)]
            if not rep:
                res.notes.append(f"replica {rk}={rv}: no such run")
            for r in rep:
                for p in group_phis:
                    res.replica += compare(rk, r, base, p, p in targets)
    res.phis.sort()
    if not any(k in MEASUREMENT_KNOBS for _, kn in res.groups for k in kn):
        res.notes.append("no measurement-only variants (phi points, sampler) in the database: the planner "
                         "runs a variant only when its compaction is new")
    return res
