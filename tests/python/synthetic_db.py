"""A synthetic results database built with schemas/results.sql, holding data for
every figure: grain compactions at the eps_p of synthetic.EPS_P, measurements
with moduli and strain moments, bond-strain histograms, a bulk-solid
compaction, and a LAMMPS dump recorded in the events table."""
import os
import sqlite3

import numpy as np

import synthetic as syn

HERE = os.path.dirname(os.path.abspath(__file__))
SCHEMA = os.path.join(HERE, "..", "..", "schemas", "results.sql")
E_EFF = 3.0 * 1.24 * (1.0 - 2.0 * 0.25) / (2.0 - 2.0 * 0.25 * 0.25)
TARGETS = [0.605, 0.61, 0.62, 0.65, 0.70, 0.80, 0.84, 0.90, 0.95]


def write_dump(path, rng, grains=8, radius=3.0):
    """Grains of particles on a jittered cubic lattice inside spheres, 2 x 2 x 2 grains;
    excess strain high near the grains' contact faces."""
    rows = []
    side = 2 * 2 * radius
    pid = 0
    centres = [(radius + 2 * radius * i, radius + 2 * radius * j, radius + 2 * radius * k)
               for i in range(2) for j in range(2) for k in range(2)][:grains]
    g = np.arange(-radius, radius + 1e-9, 1.0)
    lattice = np.array([(a, b, c) for a in g for b in g for c in g if a * a + b * b + c * c <= radius * radius])
    for m, c in enumerate(centres, start=1):
        pts = c + lattice + 0.05 * rng.standard_normal(lattice.shape)
        rel = np.abs(lattice).max(axis=1) / radius
        excess = np.clip(0.3 * (rel - 0.6), 0, None) * rng.uniform(0.5, 1.0, len(lattice))
        for p, ex in zip(pts, excess):
            pid += 1
            rows.append(f"{pid} 1 {m} {p[0]:.6g} {p[1]:.6g} {p[2]:.6g} 0 0 0 0 0 0 0 0 0 {ex:.6g}")
    with open(path, "w") as f:
        f.write(f"ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n{len(rows)}\nITEM: BOX BOUNDS pp pp pp\n")
        for _ in range(3):
            f.write(f"0 {side}\n")
        f.write("ITEM: ATOMS id type mol x y z ix iy iz vx vy vz fx fy fz excess\n")
        f.write("\n".join(rows) + "\n")
    return len(rows)


def log_hist(values, lo=1e-6, hi=1.0, bins=60):
    edges = np.logspace(np.log10(lo), np.log10(hi), bins + 1)
    counts, _ = np.histogram(values, edges)
    return edges, counts


def build(path, seed=7, with_bulk=True, with_snapshot=True, noise=0.01):
    rng = np.random.default_rng(seed)
    con = sqlite3.connect(path)
    with open(SCHEMA) as f:
        con.executescript(f.read())
    con.execute("INSERT INTO campaigns (id, name, file, spec) VALUES (1, 'synthetic', 'synthetic.yaml', '')")

    def job(jid, kind, params, eps_p, parent=None):
        con.execute("INSERT INTO jobs (id, campaign_id, kind, parent_id, params, eps_p, seed, status) "
                    "VALUES (?, 1, ?, ?, ?, ?, 1, 'done')", (jid, kind, parent, params, eps_p))
        con.execute("INSERT INTO campaign_jobs VALUES (1, ?)", (jid,))

    phi = syn.phi_grid()
    ts = ("INSERT INTO timeseries (job_id, step, time, strain, phi, pressure, pxx, pyy, pzz, pxy, pxz, pyz, "
          "e_kinetic, e_bond, e_contact, contacts, frac_plastic, max_strain) "
          "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, 0, 0, 0, 0, 0, 0, 0, ?, ?)")
    for e in syn.EPS_P:
        jid = f"compact-{e:g}"
        job(jid, "compact", f"gp-compaction-v1{{scene=gp-scene-v1{{kind=grains;count=8}};eps_p={e!r}}}", e)
        p = syn.pressure(phi, e, rng, noise) * E_EFF
        x = np.clip(phi - syn.PHI_C, 0, None)
        fp = np.where(x > 0, syn.frac_plastic(np.clip(x, 1e-12, None), e), 0.0) if e < 1.0 else 0 * x
        for step, (ph, pr, f) in enumerate(zip(phi, p, fp)):
            con.execute(ts, (jid, 1000 * step, 100.0 * step, np.log(ph / phi[0]) / 3, ph, pr, pr, pr, pr,
                             f, 0.1 * x[step] ** 0.77))
        for t in TARGETS:
            mid = f"measure-{e:g}-{t:g}"
            job(mid, "measure", f"gp-measure-v1{{phi_target={t!r}}}", e, parent=jid)
            xt = t - syn.PHI_C
            r = syn.ratio(xt, e) if e < 1.0 else 1.0
            K = 2.0 * xt ** 0.5 * r ** 1.5
            G = 0.8 * xt
            nu = (3 * K - 2 * G) / (6 * K + 2 * G)
            con.execute("INSERT INTO measurements (job_id, target_phi, step, strain, phi, phi_err, phi_points, "
                        "pressure, K_P, K_P_err, G_P, G_P_err, nu_P, nu_P_err, frac_plastic, mean_strain, "
                        "rms_strain, max_strain) VALUES (?, ?, 0, 0, ?, 5e-4, 1000000, ?, ?, ?, ?, ?, ?, 0.01, "
                        "?, ?, ?, ?)",
                        (mid, t, t + 2e-4 * rng.standard_normal(), E_EFF * syn.A * xt ** 1.5 * r, K * E_EFF,
                         0.03 * K * E_EFF, G * E_EFF, 0.03 * G * E_EFF, nu,
                         syn.frac_plastic(xt, e) if e < 1.0 else 0.0, -0.05 * xt ** 1.5, 0.08 * xt ** 1.5,
                         0.1 * xt ** (1 / syn.BETA)))
            scale = 0.02 * xt ** 0.77
            comp = rng.exponential(scale, 6000)
            tens = rng.exponential(0.6 * scale, 4000)
            if e < 1.0:   # plastic bonds pile up above eps_p
                comp = np.where(comp > e, e + 0.5 * (comp - e), comp)
            for kind, vals in (("compression", comp), ("tension", tens)):
                edges, counts = log_hist(vals)
                con.executemany("INSERT INTO histograms VALUES (?, ?, ?, ?, ?, ?)",
                                [(mid, t, kind, lo, hi, int(n)) for lo, hi, n in zip(edges[:-1], edges[1:], counts)])
    if with_bulk:
        strain = np.logspace(-4, np.log10(0.2), 60)   # per-edge true strain
        for e in (1.0, 0.1, 0.02):
            jid = f"bulk-{e:g}"
            job(jid, "compact", f"gp-compaction-v1{{scene=gp-scene-v1{{kind=bulk;side=50}};eps_p={e!r}}}", e)
            ev = 3 * strain
            p = 1.24 * np.minimum(ev, 3 * e) * (1 + 0.05 * np.log1p(np.maximum(ev / (3 * e) - 1, 0)))
            for step, (s, pr) in enumerate(zip(strain, p)):
                con.execute(ts, (jid, step, float(step), s, None, pr, pr, pr, pr, 0.0, 0.0))
    if with_snapshot:
        dump = os.path.join(os.path.dirname(os.path.abspath(path)), "snap_0.02_0.84.dump")
        write_dump(dump, rng)
        con.execute("INSERT INTO events (job_id, level, message) VALUES ('measure-0.02-0.84', 'info', ?)",
                    (f"snapshot written: {os.path.basename(dump)}",))
    con.commit()
    con.close()
    return path
