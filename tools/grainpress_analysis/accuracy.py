"""Accuracy against cost (issue 6): every run of a one-at-a-time sweep compared
with the finest reference of its knob. Used by tools/accuracy (table, Pareto
figure, `accuracy` table stored back into the database).

The database is the only input, read with SQL (the statements below). What a
run is and what it varies comes from the jobs' canonical parameters
(jobs.params, campaign/spec/canonical.cpp): a run is one compaction together
with the measurement jobs of one measurement spec (same points, sampler,
moduli, ...) at its targets. Runs are grouped by eps_p and seed; the base of
a group is the run of variant 0 (the planner puts the campaign's base first),
or, without variant numbers, the run holding the most common value of every
parameter. A run's knob is the one parameter in which it differs from the
base; runs differing in more than one are left out (with a note).

The reference of each knob (the "finest" run), and why:
  protocol.dt            the smallest dt (velocity Verlet's error falls as dt^2)
  protocol.schedule      at each phi, the run compacting slowest there: its
                         realized rate d(strain)/d(time) from the time series
                         at that phi; on a tie (rates within 1%), the one that
                         took longest to get there (slower history)
  protocol.skin          the largest skin (the contact list keeps the most pairs;
                         skin should change only when the list is rebuilt)
  protocol.thermo_every  the smallest (rows, targets and stops judged most often)
  measure.phi_points,    among the runs on the same compaction, the one with the
  measure.phi_sampler    most points (the smallest phi_err on a tie): both knobs
                         are judged against the best phi of that state
  anything else          the base (said in the notes)

What is compared, at the packing fractions phi* (default: the targets of the
campaign), and how (all errors are run minus reference):
  P        P/E_eff, relative error. Compaction knobs: both runs are read at the
           strain where the reference's smoothed phi reaches phi*, i.e. on one
           phi axis; that the knob leaves phi(strain) alone is what the phi
           row checks. Measurement knobs: the same state, so the error is what
           the run's phi error does to the curve: -(dP/dphi) (phi_run - phi_ref).
  phi      Compaction knobs: phi_run - phi_ref at that strain (smoothed time-
           series phi). Measurement knobs: measured phi at the target.
  frac_plastic  fraction of plastically activated bonds, absolute error, read
           like P.
  K_P, G_P relative error at the targets, compared at equal measured phi: the
           reference's value is moved along its own curve (slope between its
           neighbouring targets) to the run's measured phi. Measurement knobs:
           the same state, so -(slope) (phi_run - phi_ref).
  wall     jobs.wall_seconds of the compaction plus its measurement jobs (the
           scene build, shared by all runs, is not counted); their
           particle_steps too, a cost that does not depend on the machine's load.

Uncertainties (one standard error, combined in quadrature over run and
reference):
  - the time-series phi has 2e4 random Monte Carlo points per row (+-0.0035):
    it is smoothed by a local quadratic regression in strain of
    ln(phi) - 3 strain (nearly flat: the grains' volume over the initial box),
    weighted by the binomial variance, with the measurements' phi (phi_err) as
    extra points; the standard error of the smoothed value is that of the
    local fit, scaled by the local reduced chi^2 when above 1.
  - P and frac_plastic at a strain: a local quadratic over the nearest rows,
    standard error from its residuals (the dynamic fluctuation of P).
  - phi from the measurements table: phi_err; K_P, G_P: K_P_err, G_P_err
    (the moduli fits), plus the slope times the phi error for the shift.
  Not included: the scatter between equivalent trajectories (a run and one
  differing at round-off diverge near jamming); a sweep can measure it with a
  value next to the base (campaigns/accuracy.yaml: dt = 0.0999).

Units: P, K_P, G_P normalised by E_eff = 0.992 k/d; phi dimensionless; wall in s.
"""
import json
import math
import re
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

# ---------------------------------------------------------------- SQL

# Restricts to the jobs of one campaign (bound parameter :campaign), or all when NULL.
IN_CAMPAIGN = """(:campaign IS NULL OR j.id IN (SELECT cj.job_id FROM campaign_jobs cj
                  JOIN campaigns c ON c.id = cj.campaign_id WHERE c.name = :campaign))"""

JOBS = f"""
SELECT j.id, j.kind, j.parent_id, j.params, j.eps_p, j.seed, j.status, j.wall_seconds, j.particle_steps
FROM jobs j WHERE j.kind IN ('compact', 'measure') AND {IN_CAMPAIGN}
ORDER BY j.kind, j.id"""

TIMESERIES = """
SELECT t.step, t.time, t.strain, t.phi, t.p_over_eeff, t.frac_plastic
FROM timeseries t WHERE t.job_id = ? ORDER BY t.step"""

MEASUREMENTS = """
SELECT m.target_phi, m.strain, m.phi, m.phi_err, m.phi_points, m.p_over_eeff,
       m.K_P / c.E_eff, m.K_P_err / c.E_eff, m.G_P / c.E_eff, m.G_P_err / c.E_eff, m.frac_plastic
FROM measurements m CROSS JOIN paper_constants c WHERE m.job_id = ? ORDER BY m.target_phi"""

ACCURACY_SCHEMA = """
CREATE TABLE IF NOT EXISTS accuracy (
  campaign      TEXT NOT NULL,   -- campaign name, or '*' for every job in the database
  eps_p         REAL,            -- yield strain of the group
  seed          INTEGER,         -- scene seed of the group
  knob          TEXT NOT NULL,   -- swept parameter (canonical name, e.g. protocol.dt, measure.phi_points)
  value         TEXT NOT NULL,   -- its value in this run
  reference     TEXT NOT NULL,   -- its value in the reference run (at this phi for protocol.schedule)
  job_id        TEXT NOT NULL,   -- the run's compaction job
  ref_job_id    TEXT NOT NULL,   -- the reference's compaction job
  quantity      TEXT NOT NULL,   -- P, phi, frac_plastic, K_P, G_P (see method)
  phi           REAL,            -- packing fraction phi* the row is about
  run_value     REAL,            -- the run's value (P, K_P, G_P over E_eff)
  ref_value     REAL,            -- the reference's value
  error         REAL,            -- run - reference, in the quantity's units
  uncertainty   REAL,            -- one standard error of error
  rel_error     REAL,            -- error / ref_value (P, K_P, G_P), NULL otherwise
  rel_uncertainty REAL,          -- uncertainty / |ref_value|
  wall_seconds  REAL,            -- the run's compaction + measurement jobs, s
  ref_wall_seconds REAL,         -- the reference's, s
  particle_steps REAL,           -- the run's particles x steps (compaction + measurements): cost free of the machine's load
  ref_particle_steps REAL,       -- the reference's
  method        TEXT NOT NULL,   -- how the two values were obtained
  created       TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
"""

COLUMNS = ("campaign", "eps_p", "seed", "knob", "value", "reference", "job_id", "ref_job_id", "quantity", "phi",
           "run_value", "ref_value", "error", "uncertainty", "rel_error", "rel_uncertainty", "wall_seconds",
           "ref_wall_seconds", "particle_steps", "ref_particle_steps", "method")

QUANTITIES = ("P", "phi", "frac_plastic", "K_P", "G_P")
RELATIVE = {"P", "K_P", "G_P"}
MEASUREMENT_KNOBS = ("measure.phi_points", "measure.phi_sampler")
TRACKING_POINTS = 20000   # campaign/run/jobs.hpp: points of the time-series rows' phi

# ---------------------------------------------------------------- canonical parameters


def parse_canonical(text: str):
    """The canonical text 'tag{key=value;...}' as nested dicts; lists '[...]' as
    tuples; bare words as numbers where they read as one, else strings."""
    pos = 0

    def value():
        nonlocal pos
        if text.startswith("[", pos):
            pos += 1
            items = []
            while not text.startswith("]", pos):
                items.append(value())
                if text.startswith(",", pos):
                    pos += 1
            pos += 1
            return tuple(items)
        m = re.compile(r"[^{}\[\];,=|]*").match(text, pos)
        word = m.group(0)
        pos = m.end()
        if text.startswith("{", pos):
            pos += 1
            d = {"_tag": word}
            while not text.startswith("}", pos):
                k = re.compile(r"[^=]*").match(text, pos)
                key = k.group(0)
                pos = k.end() + 1
                d[key] = value()
                if text.startswith(";", pos):
                    pos += 1
            pos += 1
            return d
        return _number(word)

    out = value()
    if pos != len(text):
        raise ValueError(f"canonical parameters: unexpected {text[pos:pos + 20]!r} at {pos}")
    return out


def _number(word: str):
    if word in ("none", ""):
        return None
    if word in ("true", "false"):
        return word == "true"
    try:
        return int(word)
    except ValueError:
        pass
    try:
        return float(word)
    except ValueError:
        return word


def _freeze(v):
    if isinstance(v, dict):
        return tuple(sorted((k, _freeze(x)) for k, x in v.items()))
    if isinstance(v, (list, tuple)):
        return tuple(_freeze(x) for x in v)
    return v


def flatten(d: dict, prefix: str = "", into: Optional[dict] = None) -> dict:
    """{'protocol.dt': 0.1, 'protocol.schedule': (...), ...}: dicts flattened, lists kept whole."""
    into = {} if into is None else into
    for k, v in d.items():
        if k == "_tag":
            continue
        key = prefix + k
        if isinstance(v, dict) and k not in ("scene",):
            flatten(v, key + ".", into)
        else:
            into[key] = _freeze(v)
    return into


def schedule_label(sched) -> str:
    """A schedule (tuple of frozen seg dicts) as '1e-4>e0.03 1e-5>phi0.545 1e-9+e1e-05 1e-3'
    (>: until a strain or phi; +: for a strain from where the segment starts; an
    adaptive segment as 'I1e-4[1e-7,1e-4]': its inertial number and rate bounds)."""
    parts = []
    for seg in sched:
        s = dict(seg)
        if s.get("inertial_number") is not None:   # adaptive: I[rate_min,rate_max]
            txt = (f"I{s['inertial_number']:.0e}[{s['rate_min']:.0e},{s['rate_max']:.0e}]").replace("e-0", "e-")
        else:
            txt = f"{s.get('rate'):.0e}".replace("e-0", "e-")
        if s.get("until_strain") is not None and math.isfinite(s["until_strain"]):
            txt += f">e{s['until_strain']:g}"
        if s.get("until_phi") is not None and math.isfinite(s["until_phi"]):
            txt += f">phi{s['until_phi']:g}"
        if s.get("for_strain") is not None and math.isfinite(s["for_strain"]):
            txt += f"+e{s['for_strain']:g}"
        parts.append(txt)
    return " ".join(parts)


def value_label(knob: str, v, others=()) -> str:
    if knob.endswith("schedule") and isinstance(v, tuple):
        labels = [schedule_label(o) for o in others] if others else []
        full = schedule_label(v)
        if len(labels) > 1:   # drop the segments every schedule of the knob shares
            words = [l.split(" ") for l in labels]
            n = 0
            while all(len(w) > n + 1 for w in words) and len({w[n] for w in words}) == 1:
                n += 1
            if n:
                return "..." + " ".join(full.split(" ")[n:])
        return full
    if isinstance(v, int) and not isinstance(v, bool):
        return f"{v:.3g}"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)

# ---------------------------------------------------------------- runs


@dataclass
class Run:
    compact_id: str
    eps_p: Optional[float]
    seed: Optional[int]
    params: Dict[str, object]                  # flattened compaction + measure.* parameters
    variant: Optional[int]
    wall: float                                # compaction + its measurement jobs, s
    psteps: float = 0.0                        # their particle-steps (load-independent cost)
    targets: List[float] = field(default_factory=list)  # targets its measurement jobs were planned at
    measure_ids: List[str] = field(default_factory=list)
    ts: Optional[np.ndarray] = None            # rows: step, time, strain, phi, P, frac_plastic
    meas: Dict[float, tuple] = field(default_factory=dict)  # target -> row of MEASUREMENTS
    knob: Optional[str] = None
    label: str = ""
    smooth: Optional["PhiAxis"] = None


def load_runs(con, campaign=None) -> Tuple[List[Run], List[str]]:
    """Every run (compaction x measurement spec) whose compaction is done."""
    notes = []
    rows = con.execute(JOBS, {"campaign": campaign}).fetchall()
    compacts, measures = {}, defaultdict(list)
    for jid, kind, parent, params, eps_p, seed, status, wall, psteps in rows:
        try:
            p = json.loads(params)
        except ValueError:
            notes.append(f"job {jid}: params not JSON, skipped")
            continue
        canon = p.get("canonical", "")
        if kind == "compact":
            compacts[jid] = (canon, eps_p, seed, status, wall or 0.0, p.get("variant"), psteps or 0)
        else:
            spec = canon.split("|", 1)[1] if "|" in canon else canon
            measures[parent].append((jid, spec, status, wall or 0.0, p.get("variant"), psteps or 0,
                                     p.get("target_phi")))
    runs = []
    for cid, (canon, eps_p, seed, status, wall, variant, psteps) in sorted(compacts.items()):
        if status != "done":
            notes.append(f"compaction {cid}: {status}, left out")
            continue
        try:
            cp = parse_canonical(canon)
        except ValueError as e:
            notes.append(f"compaction {cid}: {e}")
            continue
        base = flatten({k: v for k, v in cp.items() if k not in ("seed", "scene")})
        base.pop("model.eps_p", None)
        base["scene"] = _freeze(cp.get("scene"))
        specs = defaultdict(list)
        for mid, spec, mstatus, mwall, mvar, mps, mtarget in measures.get(cid, []):
            try:
                mp = parse_canonical(spec)
            except ValueError as e:
                notes.append(f"measurement {mid}: {e}")
                continue
            mp.pop("phi_target", None)
            key = _freeze(mp)
            specs[key].append((mid, mp, mstatus, mwall, mvar, mps, mtarget))
        ts = np.array(con.execute(TIMESERIES, (cid,)).fetchall(), dtype=float).reshape(-1, 6)
        # Measurement rows are keyed by the compaction (campaign/run/jobs.cpp); rows keyed by
        # a measurement job's own id are taken as that job's.
        shared = _measurements(con, cid)
        if not specs:
            runs.append(Run(cid, eps_p, seed, dict(base), variant, wall, float(psteps), ts=ts, meas=shared,
                            targets=sorted(shared)))
            continue
        fallback = 0
        for key, ms in specs.items():
            prm = dict(base)
            prm.update({"measure." + k: v for k, v in flatten(ms[0][1]).items()})
            done = [m for m in ms if m[2] == "done"]
            r = Run(cid, eps_p, seed, prm, min((m[4] for m in ms if m[4] is not None), default=variant),
                    wall + sum(m[3] for m in done), float(psteps + sum(m[5] for m in done)),
                    measure_ids=[m[0] for m in done], ts=ts,
                    targets=sorted({float(m[6]) for m in ms if m[6] is not None}))
            for mid in r.measure_ids:
                r.meas.update(_measurements(con, mid))
            if not r.meas:
                pts = prm.get("measure.phi_points")
                r.meas = {t: v for t, v in shared.items() if len(specs) == 1 or v[4] == pts}
                fallback += 1
            runs.append(r)
        if fallback > 1:
            notes.append(f"compaction {cid}: {fallback} measurement specs share one set of measurement rows "
                         "(keyed by compaction and target): each gets the rows with its phi_points")
    return runs, notes


def _measurements(con, job_id) -> Dict[float, tuple]:
    return {float(r[0]): tuple(np.nan if x is None else float(x) for x in r)
            for r in con.execute(MEASUREMENTS, (job_id,)).fetchall()}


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


def rows(res: Result) -> List[tuple]:
    """The comparisons, and the replica's rows with knob 'replica:<knob>' against the base."""
    name = res.campaign or "*"
    out = []
    for c in res.comparisons + res.replica:
        def f(x):
            return None if x is None or not np.isfinite(x) else float(x)
        knob = c.knob if not any(c is r for r in res.replica) else "replica:" + c.knob
        out.append((name, c.run.eps_p, c.run.seed, knob, c.run.label or "base", ref_name(c.knob, c.ref),
                    c.run.compact_id, c.ref.compact_id, c.quantity, c.phi, f(c.run_value), f(c.ref_value),
                    f(c.error), f(c.uncertainty), f(c.rel_error), f(c.rel_uncertainty), c.run.wall, c.ref.wall,
                    c.run.psteps, c.ref.psteps, c.method))
    if res.replica:
        runs = sorted({f"{c.knob}={c.run.label}" for c in res.replica})
        for q in QUANTITIES:
            for p in res.phis:
                v, n = res.scatter(q, p)
                if v is None:
                    continue
                rel = q in RELATIVE
                out.append((name, res.replica[0].run.eps_p, res.replica[0].run.seed, "scatter",
                            f"rms of {n} run(s) minus the base", "base", res.replica[0].ref.compact_id,
                            res.replica[0].ref.compact_id, q, p, None, None, None if rel else v, None,
                            v if rel else None, None, None, res.replica[0].ref.wall, None,
                            res.replica[0].ref.psteps, "rms over the equivalent runs " + ", ".join(runs)
                            + " of their difference from the base"))
    return out


def store(con, res: Result) -> int:
    """Replaces the campaign's rows of the `accuracy` table (created if absent) in one transaction."""
    name = res.campaign or "*"
    rs = rows(res)
    with con:
        con.executescript(ACCURACY_SCHEMA)
        con.execute("DELETE FROM accuracy WHERE campaign = ?", (name,))
        con.executemany(f"INSERT INTO accuracy ({', '.join(COLUMNS)}) VALUES ({', '.join('?' * len(COLUMNS))})",
                        rs)
    return len(rs)

# ---------------------------------------------------------------- table


def _cell(c: Optional[Comparison], scale=100.0, digits=2) -> str:
    if c is None:
        return "-"
    e, s = c.shown
    if e is None or not np.isfinite(e):
        return "-"
    if s is None or not np.isfinite(s):
        return f"{e * scale:+.{digits}f}"
    return f"{e * scale:+.{digits}f}({s * scale:.{digits}f})"


def _worst(cs: List[Comparison]) -> Optional[Comparison]:
    good = [c for c in cs if c.shown[0] is not None and np.isfinite(c.shown[0])]
    return max(good, key=lambda c: abs(c.shown[0])) if good else None


def ref_name(knob: str, ref: Run) -> str:
    """A reference's label in the context of a knob (another knob's run names its knob)."""
    lab = ref.label or "base"
    return lab if ref.knob in (None, knob) else f"{ref.knob}={lab}"


BLOCKS = (("P", 100.0, "P/E_eff: relative error, %"), ("phi", 1e3, "phi: error, 1e-3"),
          ("frac_plastic", 1e3, "fraction of plastic bonds: error, 1e-3"),
          ("K_P", 100.0, "K_P: relative error, %"), ("G_P", 100.0, "G_P: relative error, %"))


def format_table(res: Result) -> str:
    """One block per quantity (BLOCKS): per knob its reference, then every run by wall
    time with its error at each phi* and one standard error in brackets; 'ref' where the
    run is the reference; last, the scatter between equivalent runs (--replica)."""
    by = defaultdict(list)
    for c in res.comparisons:
        by[(id(c.run), c.knob, c.quantity, c.phi)].append(c)
    out = []
    for base, knobs in res.groups:
        out.append(f"eps_p = {base.eps_p:g}, seed {base.seed}: base = compaction {base.compact_id}")
        for q, scale, title in BLOCKS:
            head = ["", "value", "wall s"] + [f"@{p:g}" for p in res.phis]
            lines = []
            for knob, krs in sorted(knobs.items()):
                refs = {p: res.references.get((id(base), knob, p)) for p in res.phis}
                names = []
                for r in refs.values():
                    if r is not None and ref_name(knob, r) not in names:
                        names.append(ref_name(knob, r))
                lines.append((f"{knob}  (reference: {'; '.join(names)})", None))
                for r in sorted(krs, key=lambda r: r.wall):
                    cells = []
                    for p in res.phis:
                        cs = by.get((id(r), knob, q, p))
                        cells.append(_cell(cs[0], scale) if cs else ("ref" if refs.get(p) is r else "-"))
                    lines.append(("", [r.label or "base", f"{r.wall:.1f}", *cells]))
            rep = [c for c in res.replica if c.quantity == q]
            if rep:
                cells = []
                for p in res.phis:
                    v, n = res.scatter(q, p)
                    cells.append("-" if v is None else f"{v * scale:.2f}")
                lines.append((f"scatter: rms of {res.scatter(q)[1]} equivalent run(s) minus the base", None))
                lines.append(("", ["", "", *cells]))
            rows_ = [l[1] for l in lines if l[1] is not None]
            widths = [max([len(h)] + [len(r[i - 1]) for r in rows_]) if i else 2 for i, h in enumerate(head)]
            out.append(title)
            out.append("  ".join(h.ljust(w) for h, w in zip(head, widths)).rstrip())
            for label, cells in lines:
                if cells is None:
                    out.append(label)
                else:
                    out.append("  ".join(c.ljust(w) for c, w in zip(["", *cells], widths)).rstrip())
            out.append("")
    return "\n".join(out)


def cheapest_within(res: Result, quantity: str, phi: float, tol: float, sigmas: float = 2.0):
    """Per knob: the cheapest run whose |error| + sigmas x uncertainty at phi is below tol
    (relative for P, K_P, G_P), the reference itself included (error 0 by definition):
    {knob: (run, Comparison or None for the reference)}."""
    best = {}
    for c in res.comparisons:
        if c.quantity != quantity or c.phi != phi:
            continue
        for run, comp in ((c.ref, None), (c.run, c)):
            if comp is not None:
                e, s = comp.shown
                if e is None or not np.isfinite(e):
                    continue
                if abs(e) + sigmas * (s if s is not None and np.isfinite(s) else 0.0) >= tol:
                    continue
            if c.knob not in best or run.wall < best[c.knob][0].wall:
                best[c.knob] = (run, comp)
    return best


# ---------------------------------------------------------------- figure

PANELS = (("P", "low", r"$|\Delta P/P|$ nearest jamming"), ("P", "high", r"$|\Delta P/P|$ densest"),
          ("phi", "max", r"$|\Delta\phi|$, largest"), ("frac_plastic", "high", r"$|\Delta f_\mathrm{plastic}|$ densest"),
          ("K_P", "high", r"$|\Delta K_P/K_P|$ densest"), ("G_P", "high", r"$|\Delta G_P/G_P|$ densest"))
MARKERS = "osD^vP*Xh<>"


def short_label(run: Run) -> str:
    """A run's label for the figure: a schedule past what all share whose
    segments last a strain each ('+e') is 'ramp <its first rate>', other long
    labels are cut."""
    lab = run.label or "base"
    if run.knob == "protocol.schedule" and lab.startswith("...") and "+e" in lab:
        first = lab[3:].split(" ")[0]
        return "ramp " + first.split("+")[0].split(">")[0]
    return lab if len(lab) <= 12 else lab[:11] + "~"


def _panel_points(res: Result, quantity: str, which: str):
    """{knob: [(wall, |error|, uncertainty, label)]} for one panel."""
    cs = [c for c in res.comparisons if c.quantity == quantity]
    if not cs:
        return {}, None
    phis = sorted({c.phi for c in cs if c.shown[0] is not None and np.isfinite(c.shown[0])})
    if not phis:
        return {}, None
    at = phis[0] if which == "low" else phis[-1] if which == "high" else None
    pts = defaultdict(list)
    groups = defaultdict(list)
    for c in cs:
        if at is not None and c.phi != at:
            continue
        groups[(id(c.run), c.knob)].append(c)
    for (_, knob), g in groups.items():
        w = _worst(g)
        if w is None:
            continue
        e, s = w.shown
        pts[knob].append((w.run.wall, abs(e), s if s is not None and np.isfinite(s) else 0.0, short_label(w.run)))
    return dict(pts), at


def pareto_figure(res: Result, title: str = ""):
    """Error against wall time, one marker per knob, four panels (PANELS); hollow
    markers: |error| < 2 standard errors (not distinguishable from noise); the grey
    steps join the runs no other run beats in both time and error; the red dashes,
    the rms difference of equivalent runs from the base (res.scatter)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    knobs = sorted({c.knob for c in res.comparisons})
    style = {k: (MARKERS[i % len(MARKERS)], plt.cm.tab10(i % 10)) for i, k in enumerate(knobs)}
    fig, axes = plt.subplots(2, 3, figsize=(12.5, 7.5))
    for ax, (q, which, ylabel) in zip(axes.flat, PANELS):
        pts, at = _panel_points(res, q, which)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time of the run (s)")
        ax.set_ylabel(ylabel + (f" ($\\phi^* = {at:g}$)" if at is not None else " over $\\phi^*$"))
        allp = []
        for k, ps in sorted(pts.items()):
            m, col = style[k]
            for wall, e, s, lab in ps:
                y = max(e, 1e-6)
                noise = e < 2 * s
                ax.errorbar([wall], [y], yerr=[[min(s, y * 0.9)], [s]], fmt=m, color=col, mfc="white" if noise else col,
                            ms=6, capsize=2, lw=0.8)
                ann = ax.annotate(lab, (wall, y), textcoords="offset points", xytext=(4, 3), fontsize=6, color=col)
                ann.set_in_layout(False)
                allp.append((wall, y))
            ax.plot([], [], m, color=col, label=k)
        if allp:
            allp.sort()
            front, best = [], math.inf
            for wall, y in allp:
                if y < best:
                    front.append((wall, y))
                    best = y
            fx, fy = zip(*front)
            ax.step(fx, fy, where="post", color="0.6", lw=1, zorder=0)
        if q in RELATIVE:
            ax.axhline(0.01, color="0.4", ls=":", lw=1)
            ax.text(0.01, 0.01, "1%", va="bottom", fontsize=7, color="0.4", transform=ax.get_yaxis_transform())
        if not pts:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center")
        v, n = res.scatter(q, at)
        if v is not None:
            ax.axhline(max(v, 1e-6), color="tab:red", ls="--", lw=0.8, alpha=0.7)
            ax.text(0.99, max(v, 1e-6), f"scatter of {n} equivalent runs", va="bottom", ha="right", fontsize=7,
                    color="tab:red", transform=ax.get_yaxis_transform())
        ax.grid(True, which="major", alpha=0.3)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if not handles:
        for ax in axes.flat[1:]:
            handles, labels = ax.get_legend_handles_labels()
            if handles:
                break
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5) or 1, fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0.04, 1, 0.97))
    return fig
