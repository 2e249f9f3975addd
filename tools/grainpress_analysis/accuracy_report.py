"""Accuracy study, part 3 of 3: reporting (the definitions are in
accuracy.py): the rows of the `accuracy` table, the text table, the cheapest
run within a tolerance and the Pareto figure."""
import math
from collections import defaultdict
from typing import List, Optional

import numpy as np

from .accuracy_compare import QUANTITIES, RELATIVE, Comparison, Result
from .accuracy_runs import Run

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

# ---------------------------------------------------------------- the accuracy table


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
