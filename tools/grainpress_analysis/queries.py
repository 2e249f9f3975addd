"""Every SQL statement the analysis and the figures run on a results database
(schemas/results.sql). Each is a plain string so it can be pasted into
`sqlite3` or `pandas.read_sql`; the loaders only group rows by eps_p.

Grains and bulk solid: the bulk-solid jobs (scene kind `bulk` in the canonical
parameters, campaign/spec/canonical.cpp) feed Fig. 10 only and are kept out
of every grain figure. A measurement job's parameters do not name the scene,
so it is judged by its parent compaction.
"""
import os
import re
import sqlite3
from collections import defaultdict
from typing import Dict, List, Optional, Tuple

import numpy as np

# True for a job whose own or whose parent's parameters name a bulk scene.
IS_BULK = """EXISTS (SELECT 1 FROM jobs b WHERE b.id IN (j.id, j.parent_id)
                AND (b.params LIKE '%kind=bulk%' OR b.params LIKE '%"kind":"bulk"%'
                     OR b.params LIKE '%"kind": "bulk"%'))"""

# Restricts to the jobs of one campaign (bound parameter :campaign), or all when NULL.
IN_CAMPAIGN = """(:campaign IS NULL OR j.id IN (SELECT cj.job_id FROM campaign_jobs cj
                  JOIN campaigns c ON c.id = cj.campaign_id WHERE c.name = :campaign))"""

PRESSURE_VS_PHI = f"""
SELECT v.eps_p, v.phi, v.p_over_eeff
FROM pressure_vs_phi v JOIN jobs j ON j.id = v.job_id
WHERE v.eps_p IS NOT NULL AND NOT {IS_BULK} AND {IN_CAMPAIGN}
ORDER BY v.eps_p, v.phi"""

FRAC_PLASTIC_VS_PHI = f"""
SELECT v.eps_p, v.phi, v.frac_plastic
FROM frac_plastic_vs_phi v JOIN jobs j ON j.id = v.job_id
WHERE v.eps_p IS NOT NULL AND NOT {IS_BULK} AND {IN_CAMPAIGN}
ORDER BY v.eps_p, v.phi"""

MODULI_VS_PHI = f"""
SELECT v.eps_p, COALESCE(v.phi, v.target_phi) AS phi, v.K_P_over_eeff, v.K_P_err / c.E_eff,
       v.G_P_over_eeff, v.G_P_err / c.E_eff, v.nu_P, v.nu_P_err
FROM moduli_vs_phi v JOIN jobs j ON j.id = v.job_id CROSS JOIN paper_constants c
WHERE v.eps_p IS NOT NULL AND NOT {IS_BULK} AND {IN_CAMPAIGN}
ORDER BY v.eps_p, phi"""

STRAIN_MOMENTS_VS_PHI = f"""
SELECT j.eps_p, COALESCE(m.phi, m.target_phi) AS phi, m.mean_strain, m.rms_strain, m.max_strain
FROM measurements m JOIN jobs j ON j.id = m.job_id
WHERE j.eps_p IS NOT NULL AND NOT {IS_BULK} AND {IN_CAMPAIGN}
ORDER BY j.eps_p, phi"""

# One row per bin; COALESCE picks the measured phi of the same job and target.
HISTOGRAMS = f"""
SELECT j.eps_p, h.target_phi, COALESCE(m.phi, h.target_phi) AS phi, h.kind, h.bin_lo, h.bin_hi,
       SUM(h.count) AS count
FROM histograms h JOIN jobs j ON j.id = h.job_id
LEFT JOIN measurements m ON m.job_id = h.job_id AND m.target_phi = h.target_phi
WHERE j.eps_p IS NOT NULL AND NOT {IS_BULK} AND {IN_CAMPAIGN}
GROUP BY j.eps_p, h.target_phi, h.kind, h.bin_lo, h.bin_hi
ORDER BY j.eps_p, h.target_phi, h.kind, h.bin_lo"""

BULK_PRESSURE_VS_STRAIN = f"""
SELECT v.eps_p, v.volumetric_strain, v.p_over_k
FROM bulk_pressure_vs_strain v JOIN jobs j ON j.id = v.job_id
WHERE v.eps_p IS NOT NULL AND {IS_BULK} AND {IN_CAMPAIGN}
ORDER BY v.eps_p, v.volumetric_strain"""

# Snapshot files: the artifacts table (schema 3: every file a run wrote, its
# path relative to the database's directory when below it, else absolute;
# campaign/store/store.hpp), so they are found wherever the database is. A
# database older than that: a `snapshots` table if it has one; else the
# runner's layout (campaign/run/jobs.cpp: <workdir>/snapshots/<compaction
# id>.phi<target %.6g>.dump, the database being <workdir>/results.sqlite);
# else paths that event messages mention ("snapshot ... FILE.dump").
SNAPSHOT_ARTIFACTS = f"""
SELECT j.eps_p, a.target_phi, a.path FROM artifacts a JOIN jobs j ON j.id = a.job_id
WHERE a.kind = 'snapshot' AND {IN_CAMPAIGN} ORDER BY j.eps_p, a.target_phi, a.path"""
SNAPSHOT_TABLE = f"""
SELECT j.eps_p, s.target_phi, s.path FROM snapshots s JOIN jobs j ON j.id = s.job_id
WHERE {IN_CAMPAIGN} ORDER BY j.eps_p, s.target_phi"""
SNAPSHOT_CANDIDATES = f"""
SELECT j.eps_p, m.target_phi, CASE WHEN j.kind = 'measure' THEN j.parent_id ELSE j.id END
FROM measurements m JOIN jobs j ON j.id = m.job_id
WHERE {IN_CAMPAIGN} ORDER BY j.eps_p, m.target_phi"""
SNAPSHOT_EVENTS = f"""
SELECT j.eps_p, (SELECT MIN(m.target_phi) FROM measurements m WHERE m.job_id = e.job_id), e.message
FROM events e LEFT JOIN jobs j ON j.id = e.job_id
WHERE e.message LIKE '%snapshot%' AND (e.job_id IS NULL OR {IN_CAMPAIGN}) ORDER BY e.id"""


def connect(path: str) -> sqlite3.Connection:
    """Opens an existing results database (never creates one: a typo in the path is an error)."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such results database")
    con = sqlite3.connect(path)
    try:
        con.execute("SELECT 1 FROM jobs LIMIT 1")
    except sqlite3.DatabaseError as e:
        con.close()
        raise RuntimeError(f"{path}: not a grainpress results database ({e})") from None
    return con


def _rows(con, sql, campaign):
    return con.execute(sql, {"campaign": campaign}).fetchall()


def _by_eps(rows, ncols) -> Dict[float, Tuple[np.ndarray, ...]]:
    groups = defaultdict(list)
    for r in rows:
        groups[float(r[0])].append(r[1:])
    out = {}
    for e, rs in sorted(groups.items(), reverse=True):
        a = np.array(rs, dtype=float).reshape(-1, ncols)  # None -> nan
        out[e] = tuple(a[:, k] for k in range(ncols))
    return out


def pressure_curves(con, campaign=None):
    """{eps_p: (phi, P/E_eff)} of the grain compactions, seeds pooled, by phi; eps_p descending."""
    return _by_eps(_rows(con, PRESSURE_VS_PHI, campaign), 2)


def frac_plastic_curves(con, campaign=None):
    """{eps_p: (phi, fraction of plastically activated bonds)}."""
    return _by_eps(_rows(con, FRAC_PLASTIC_VS_PHI, campaign), 2)


def moduli(con, campaign=None):
    """{eps_p: (phi, K_P/E_eff, err, G_P/E_eff, err, nu_P, err)}."""
    return _by_eps(_rows(con, MODULI_VS_PHI, campaign), 7)


def strain_moments(con, campaign=None):
    """{eps_p: (phi, mean bond strain, rms, max |strain|)}."""
    return _by_eps(_rows(con, STRAIN_MOMENTS_VS_PHI, campaign), 4)


def bulk_curves(con, campaign=None):
    """{eps_p: (true volumetric strain, P/K)} of the bulk-solid compactions."""
    return _by_eps(_rows(con, BULK_PRESSURE_VS_STRAIN, campaign), 2)


def histograms(con, campaign=None):
    """{(eps_p, target_phi): {"phi": measured phi, kind: (bin_lo, bin_hi, count)}},
    counts summed over seeds."""
    out = defaultdict(dict)
    tmp = defaultdict(list)
    for eps_p, target, phi, kind, lo, hi, n in _rows(con, HISTOGRAMS, campaign):
        key = (float(eps_p), float(target))
        out[key]["phi"] = float(phi)
        tmp[key + (kind,)].append((lo, hi, n))
    for (e, t, kind), rs in tmp.items():
        a = np.array(rs, dtype=float)
        out[(e, t)][kind] = (a[:, 0], a[:, 1], a[:, 2])
    return dict(out)


_PATH = re.compile(r"(\S+\.(?:dump|lammpstrj))\b")


def snapshot_paths(con, db_path: str, campaign=None) -> List[Tuple[Optional[float], Optional[float], str]]:
    """[(eps_p, target_phi, path)] of the snapshot files the database knows,
    paths relative to the database's directory resolved."""
    base = os.path.dirname(os.path.abspath(db_path))
    found = []
    tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type IN ('table', 'view')")}
    if "artifacts" in tables:
        found = [(e, t, p) for e, t, p in _rows(con, SNAPSHOT_ARTIFACTS, campaign)]
    if not found and "snapshots" in tables:
        try:
            found = [(e, t, p) for e, t, p in _rows(con, SNAPSHOT_TABLE, campaign)]
        except sqlite3.DatabaseError:
            found = []
    if not found:
        # the runner keys measurements by their compaction's id, which names the
        # file; a database keyed by measurement job ids names it by their parent
        for e, t, compaction in _rows(con, SNAPSHOT_CANDIDATES, campaign):
            p = os.path.join(base, "snapshots", "%s.phi%.6g.dump" % (compaction, t))
            if os.path.isfile(p):
                found.append((e, t, p))
    if not found:
        for e, t, msg in _rows(con, SNAPSHOT_EVENTS, campaign):
            for p in _PATH.findall(msg):
                found.append((e, t, p))
    return [(e, t, p if os.path.isabs(p) else os.path.join(base, p)) for e, t, p in found]


def file_checksum(path: str) -> str:
    """The checksum the artifacts table records (campaign/store/store.hpp,
    file_checksum): 'fnv1a64:' and 16 hex digits of FNV-1a (64 bit) over the
    file's bytes. Pure Python: about 10 MB/s, for tests and small files."""
    h = 0xcbf29ce484222325
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            for byte in block:
                h = ((h ^ byte) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return "fnv1a64:%016x" % h


def recorded_artifact(con, db_path: str, path: str) -> Optional[Tuple[int, str]]:
    """(size, checksum) the artifacts table records for the file at `path`
    (as snapshot_paths resolves it), or None if it records none (or has no table)."""
    base = os.path.dirname(os.path.abspath(db_path))
    try:
        rows = con.execute("SELECT path, size, checksum FROM artifacts").fetchall()
    except sqlite3.DatabaseError:
        return None
    want = os.path.realpath(path)
    for p, size, checksum in rows:
        if os.path.realpath(p if os.path.isabs(p) else os.path.join(base, p)) == want:
            return int(size), checksum
    return None
