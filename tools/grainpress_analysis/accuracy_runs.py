"""Accuracy study, part 1 of 3: reading the runs (the definitions are in
accuracy.py). A run is one compaction job together with the measurement jobs
of one measurement spec at its targets; what it varies comes from the jobs'
parameters as JSON (jobs.params, campaign/store/params_json.hpp), flattened
to 'protocol.dt', 'measure.phi_points', ...; its time series and
measurements from their tables."""
import json
import math
from collections import defaultdict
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

# ---------------------------------------------------------------- parameters


def _freeze(v):
    if isinstance(v, dict):
        return tuple(sorted((k, _freeze(x)) for k, x in v.items()))
    if isinstance(v, (list, tuple)):
        return tuple(_freeze(x) for x in v)
    return v


def flatten(d: dict, prefix: str = "", into: Optional[dict] = None) -> dict:
    """{'protocol.dt': 0.1, 'protocol.schedule': (...), ...}: dicts flattened, lists kept whole,
    format tags left out."""
    into = {} if into is None else into
    for k, v in d.items():
        if k == "format":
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
    smooth: Optional[object] = None            # accuracy_compare.PhiAxis of ts, set by analyse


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
        if not isinstance(p, dict) or "format" not in p:
            # schema 3 and older kept the canonical string in params: `grainpress run` upgrades the database
            notes.append(f"job {jid}: params without parameters (a database of schema 3 or older?), skipped")
            continue
        variant = p.pop("variant", None)
        if kind == "compact":
            compacts[jid] = (p, eps_p, seed, status, wall or 0.0, variant, psteps or 0)
        else:
            target = p.pop("target_phi", None)
            for k in ("parent", "phi_target"):   # the spec is what is left: the same for every target
                p.pop(k, None)
            measures[parent].append((jid, p, status, wall or 0.0, variant, psteps or 0, target))
    runs = []
    for cid, (cp, eps_p, seed, status, wall, variant, psteps) in sorted(compacts.items()):
        if status != "done":
            notes.append(f"compaction {cid}: {status}, left out")
            continue
        base = flatten({k: v for k, v in cp.items() if k not in ("seed", "scene")})
        base.pop("model.eps_p", None)
        base["scene"] = _freeze(cp.get("scene"))
        specs = defaultdict(list)
        for mid, mp, mstatus, mwall, mvar, mps, mtarget in measures.get(cid, []):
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
