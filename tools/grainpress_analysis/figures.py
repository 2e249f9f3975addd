"""The paper's figures, one function each, from a results database. Each takes a
Context and returns a matplotlib Figure, or raises Skip with the reason when
the database holds none of its data (so a partial database still plots).

Normalisations as in the paper: P, K_P and G_P by E_eff = 0.992 k/d, the bulk
solid's P by K = 1.24 k/d. phi_c and beta come from the analysis of the same
database (analysis.analyse), or the paper's values where the fit is not possible.
"""
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from . import PAPER_BETA, fits, queries  # noqa: E402
from .analysis import Results  # noqa: E402
from .dump import DumpError, read_last_frame  # noqa: E402
from .render import draw_packing  # noqa: E402

EPS = r"\epsilon_p"
X_LABEL = r"$\phi - \phi_c$"


class Skip(Exception):
    """The database holds no data for this figure."""


@dataclass
class Context:
    con: object
    db_path: str
    res: Results
    campaign: Optional[str] = None
    snapshots: List[str] = field(default_factory=list)   # --snapshot files, override the database's
    phi_c: float = 0.0
    beta: float = PAPER_BETA
    excess_max: float = 0.25                              # Fig. 2's white end (the paper's)
    colours: Dict[float, tuple] = field(default_factory=dict)

    def colour(self, eps_p: float):
        if eps_p not in self.colours:
            self.colours[eps_p] = plt.cm.tab10(len(self.colours) % 10)
        return self.colours[eps_p]


def eps_label(e: float) -> str:
    return f"${EPS} = {e:g}$"


def guide(ax, x_lo, x_hi, anchor_x, anchor_y, slope, label, style="--"):
    """Power-law guide y = anchor_y (x / anchor_x)^slope on [x_lo, x_hi]."""
    x = np.logspace(np.log10(x_lo), np.log10(x_hi), 20)
    ax.plot(x, anchor_y * (x / anchor_x) ** slope, style, color="k", lw=1.0, label=label)


def geo_anchor(xs, ys, factor=0.5):
    """A point beside the data (geometric centre, y scaled by factor) for a guide."""
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    ok = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return None
    return 10 ** np.mean(np.log10(x[ok])), factor * 10 ** np.mean(np.log10(y[ok]))


def positive(x, y, *more):
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    return (x[ok], y[ok]) + tuple(np.asarray(m, float)[ok] for m in more)


# ---------------------------------------------------------------------------

def fig02_packing(ctx: Context):
    """Packings coloured by the average excess strain above eps_p (Fig. 2)."""
    if ctx.snapshots:
        items = [(None, None, p) for p in ctx.snapshots]
    else:
        items = queries.snapshot_paths(ctx.con, ctx.db_path, ctx.campaign)
        if not items:
            raise Skip("no snapshot file recorded in the database (pass --snapshot FILE)")
        # one per eps_p, the densest (last target), as in the paper's panels a-d
        per = {}
        for e, t, p in items:
            per[e] = (e, t, p)
        items = [per[e] for e in sorted(per, key=lambda v: -1 if v is None else -v)][:4]
    frames = []
    for e, t, p in items:
        if not os.path.isfile(p):
            raise Skip(f"snapshot {p} does not exist")
        rec = None if ctx.snapshots else queries.recorded_artifact(ctx.con, ctx.db_path, p)
        if rec is not None and os.path.getsize(p) != rec[0]:  # a cheap check; the checksum needs a whole read
            raise Skip(f"snapshot {p} is not the file the run wrote ({os.path.getsize(p)} bytes, "
                       f"the database records {rec[0]})")
        try:
            frames.append((e, t, p, read_last_frame(p)))
        except DumpError as err:
            raise Skip(f"snapshot unreadable: {err}")
    n = len(frames)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n + 0.8, 4.6), squeeze=False)
    sm = None
    for ax, (e, t, p, fr), letter in zip(axes[0], frames, "abcd"):
        sm = draw_packing(ax, fr, vmax=ctx.excess_max)
        what = [f"({letter})"]
        if e is not None:
            what.append(eps_label(e))
        if t is not None:
            what.append(rf"$\phi \approx {t:.2f}$")
        if e is None and t is None:
            what.append(os.path.basename(p))
        ax.set_title(" ".join(what), fontsize=10)
    cb = fig.colorbar(sm, ax=axes[0].tolist(), shrink=0.8, pad=0.02)
    cb.set_label(r"average excess bond strain above $\epsilon_p$")
    return fig


def fig03_pressure(ctx: Context):
    """P/E_eff against phi per eps_p; inset against phi - phi_c with the 3/2 guide (Fig. 3)."""
    P = queries.pressure_curves(ctx.con, ctx.campaign)
    if not P:
        raise Skip("no pressure against phi (pressure_vs_phi is empty)")
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ins = ax.inset_axes([0.56, 0.16, 0.41, 0.4])
    for e, (phi, p) in P.items():
        phi_p, pp = positive(phi, p)
        ax.plot(phi_p, pp, "-", color=ctx.colour(e), label=eps_label(e))
        x, y = positive(phi - ctx.phi_c, p)
        ins.plot(x, y, "-", color=ctx.colour(e), lw=1)
    ax.axvline(1.0, ls="--", color="gray", lw=1)
    ax.set_yscale("log")
    top = max((positive(phi, p)[1].max(initial=0) for phi, p in P.values()), default=0)
    if top > 0:   # six decades: the pre-jamming rattle floor would otherwise squash the curves
        ax.set_ylim(bottom=max(ax.get_ylim()[0], 1e-6 * top))
    ax.set_xlabel(r"packing fraction $\phi$")
    ax.set_ylabel(r"$P / E_\mathrm{eff}$")
    ax.legend(loc="upper left", fontsize=8)
    f = ctx.res.phi_c_fit
    xs = [positive(phi - ctx.phi_c, p)[0] for phi, p in P.values()]
    ys = [positive(phi - ctx.phi_c, p)[1] for phi, p in P.values()]
    an = (1.0, f.amplitude) if f else geo_anchor(xs, ys, 1.0)
    if an and np.concatenate(xs).size:
        allx = np.concatenate(xs)
        guide(ins, allx.min(), allx.max(), an[0], an[1], 1.5, "3/2")
    ins.set_xscale("log")
    ins.set_yscale("log")
    ins.set_xlabel(X_LABEL + rf", $\phi_c = {ctx.phi_c:.4f}$", fontsize=8)
    ins.set_ylabel(r"$P / E_\mathrm{eff}$", fontsize=8)
    ins.tick_params(labelsize=7)
    ins.legend(fontsize=7, loc="upper left")
    return fig


def fig05_moduli(ctx: Context):
    """K_P and G_P against phi - phi_c with 1/2 and 1 guides, nu_P inset (Fig. 5)."""
    M = queries.moduli(ctx.con, ctx.campaign)
    M = {e: v for e, v in M.items() if np.isfinite(v[1]).any() or np.isfinite(v[3]).any()}
    if not M:
        raise Skip("no moduli measured (moduli_vs_phi has no K_P or G_P)")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6))
    ins = a.inset_axes([0.58, 0.1, 0.38, 0.36])
    kx, ky, gx, gy = [], [], [], []
    for e, (phi, K, Ke, G, Ge, nu, nue) in M.items():
        x = phi - ctx.phi_c
        xk, k, ke = positive(x, K, Ke)
        a.errorbar(xk, k, yerr=np.where(np.isfinite(ke), ke, 0), fmt="o-", ms=3, color=ctx.colour(e),
                   label=eps_label(e))
        xg, g, ge = positive(x, G, Ge)
        b.errorbar(xg, g, yerr=np.where(np.isfinite(ge), ge, 0), fmt="s-", ms=3, color=ctx.colour(e),
                   label=eps_label(e))
        ok = (x > 0) & np.isfinite(nu)
        ins.plot(x[ok], nu[ok], "o-", ms=2, lw=1, color=ctx.colour(e))
        kx.append(xk), ky.append(k), gx.append(xg), gy.append(g)
    for ax, xs, ys, slope, lab, q in ((a, kx, ky, 0.5, "1/2", "K_P"), (b, gx, gy, 1.0, "1", "G_P")):
        an = geo_anchor(xs, ys)
        if an:
            allx = np.concatenate(xs)
            guide(ax, allx.min(), allx.max(), an[0], an[1], slope, lab)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(X_LABEL)
        ax.set_ylabel(rf"${q} / E_\mathrm{{eff}}$")
    a.set_title("(a) bulk modulus", fontsize=10)
    b.set_title("(b) shear modulus", fontsize=10)
    b.legend(fontsize=8)
    a.legend(fontsize=8, loc="upper left")
    ins.set_xscale("log")
    ins.set_ylabel(r"$\nu_P$", fontsize=8)
    ins.set_xlabel(X_LABEL, fontsize=8)
    ins.tick_params(labelsize=7)
    return fig


def fig06_pressure_ratio(ctx: Context):
    """P/P_elastic against phi - phi_c and against (phi - phi_c) eps_p^-beta (Fig. 6)."""
    res = ctx.res
    if not res.ratio_curves or res.elastic_eps_p is None:
        raise Skip("no pressure curves to compare with the elastic limit")
    P = queries.pressure_curves(ctx.con, ctx.campaign)
    spline = fits.elastic_spline(*P[res.elastic_eps_p])
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for e, (phi, p) in P.items():
        x, r = fits.pressure_ratio(phi, p, spline, ctx.phi_c, x_min=1e-12)
        a.plot(x, r, "-", color=ctx.colour(e), label=eps_label(e))
    a.axvline(res_x_min(res), ls=":", color="gray", lw=1)
    us, rs = [], []
    for e, x, r in res.ratio_curves:
        u = x * e ** -ctx.beta
        b.plot(u, r, "-", color=ctx.colour(e), label=eps_label(e))
        if e != res.elastic_eps_p:
            us.append(u), rs.append(r)
    d = res.decay
    if d:
        um = np.sqrt(d.u_lo * d.u_hi)
        guide(b, d.u_lo, d.u_hi, um, 0.7 * 10 ** (d.intercept + d.slope * np.log10(um)), -0.5, "slope -1/2")
    elif us and np.concatenate(us).size:
        u = np.concatenate(us)
        guide(b, np.median(u), u.max(), u.max(), 0.7 * np.concatenate(rs).min(), -0.5, "slope -1/2")
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylabel(r"$P / P_\mathrm{elastic}$")
    a.set_xlabel(X_LABEL)
    b.set_xlabel(rf"$(\phi - \phi_c)\,{EPS}^{{-\beta}}$,  $\beta = {ctx.beta:.2f}$")
    a.set_title(rf"(a) all $\phi$ (dotted: $\phi - \phi_c = {res_x_min(res):g}$)", fontsize=10)
    b.set_title(rf"(b) $\phi - \phi_c > {res_x_min(res):g}$", fontsize=10)
    a.legend(fontsize=8, loc="lower left")
    b.legend(fontsize=8, loc="lower left")
    return fig


def res_x_min(res):
    from .analysis import X_MIN
    return X_MIN


def _fractions(h):
    """(centres, fraction of bonds) per kind of one (eps_p, target) histogram set;
    fractions of all bonds counted in the compression and tension histograms
    (or in the linear one if those are absent)."""
    kinds = [k for k in ("compression", "tension") if k in h]
    total = sum(h[k][2].sum() for k in kinds) if kinds else (h["linear"][2].sum() if "linear" in h else 0)
    out = {}
    for k in ("compression", "tension", "linear"):
        if k in h and total > 0:
            lo, hi, n = h[k]
            c = np.sqrt(lo * hi) if k != "linear" and (lo > 0).all() else 0.5 * (lo + hi)
            out[k] = (c, n / total)
    return out


def _hist_axes(fig, kinds, ncols):
    rows = [k for k in ("compression", "tension") if k in kinds] or ["linear"]
    axes = fig.subplots(len(rows), ncols, squeeze=False, sharex="row", sharey="row")
    return rows, axes


def _label_hist_axis(ax, kind):
    if kind == "linear":
        ax.set_xlabel(r"bond strain $\epsilon$")
        ax.set_yscale("log")
    else:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(rf"$|\epsilon|$ ({kind})")
    ax.set_ylabel("fraction of bonds per bin")


def fig07_strain_elastic(ctx: Context):
    """Bond-strain distributions in the elastic limit across phi (Fig. 7)."""
    H = queries.histograms(ctx.con, ctx.campaign)
    if not H:
        raise Skip("no bond-strain histograms")
    e_el = 1.0 if any(e == 1.0 for e, _ in H) else max(e for e, _ in H)
    sets = sorted((t, h) for (e, t), h in H.items() if e == e_el)
    kinds = set().union(*(h.keys() for _, h in sets))
    fig = plt.figure(figsize=(6.4, 7.0) if {"compression", "tension"} & kinds else (6.4, 4.8))
    rows, axes = _hist_axes(fig, kinds, 1)
    cmap = plt.cm.viridis
    for i, (t, h) in enumerate(sets):
        fr = _fractions(h)
        col = cmap(i / max(len(sets) - 1, 1))
        for r, kind in enumerate(rows):
            if kind in fr:
                c, f = positive(*fr[kind]) if kind != "linear" else (fr[kind][0], fr[kind][1])
                if kind == "linear":
                    c, f = c[f > 0], f[f > 0]
                axes[r, 0].plot(c, f, "-", color=col, label=rf"$\phi = {h['phi']:.2f}$")
    for r, kind in enumerate(rows):
        _label_hist_axis(axes[r, 0], kind)
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title(rf"elastic limit, ${EPS} = {e_el:g}$", fontsize=10)
    fig.tight_layout()
    return fig


def fig08_strain_eps_p(ctx: Context):
    """Distributions across eps_p at three phi; dotted below eps_p, solid above (Fig. 8)."""
    H = queries.histograms(ctx.con, ctx.campaign)
    if not H:
        raise Skip("no bond-strain histograms")
    targets = sorted({t for _, t in H})
    chosen = []
    for want in (0.61, 0.70, 0.84):                     # the paper's panels
        left = [t for t in targets if t not in chosen]
        if left:
            chosen.append(min(left, key=lambda t: abs(t - want)))
    chosen.sort()
    kinds = set().union(*(h.keys() for h in H.values()))
    fig = plt.figure(figsize=(4.2 * len(chosen), 7.0 if {"compression", "tension"} & kinds else 4.2))
    rows, axes = _hist_axes(fig, kinds, len(chosen))
    for col, t in enumerate(chosen):
        phis = []
        for (e, tt), h in sorted(H.items(), key=lambda kv: -kv[0][0]):
            if tt != t:
                continue
            phis.append(h["phi"])
            fr = _fractions(h)
            for r, kind in enumerate(rows):
                if kind not in fr:
                    continue
                c, f = fr[kind]
                ok = f > 0
                c, f = c[ok], f[ok]
                mag = np.abs(c)
                below = mag < e
                ax = axes[r, col]
                # dotted part and solid part share the crossing bin so the line is unbroken
                k = np.flatnonzero(~below)
                ax.plot(np.where(below | (np.arange(c.size) == (k[0] if k.size else -1)), c, np.nan), f, ":",
                        color=ctx.colour(e))
                ax.plot(np.where(~below, c, np.nan), f, "-", color=ctx.colour(e), label=eps_label(e))
        for r, kind in enumerate(rows):
            _label_hist_axis(axes[r, col], kind)
        axes[0, col].set_title(f"({'abc'[col]}) " + rf"$\phi \approx {np.mean(phis):.2f}$", fontsize=10)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig09_frac_plastic(ctx: Context):
    """Fraction of plastically activated bonds against phi - phi_c, raw and scaled (Fig. 9)."""
    F = queries.frac_plastic_curves(ctx.con, ctx.campaign)
    F = {e: v for e, v in F.items() if (v[1] > 0).any()}
    if not F:
        raise Skip("no plastically activated bonds in any compaction (frac_plastic_vs_phi all zero or empty)")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for e, (phi, fr) in F.items():
        x, y = positive(phi - ctx.phi_c, fr)
        a.plot(x, y, "-", color=ctx.colour(e), label=eps_label(e))
        b.plot(x * e ** -ctx.beta, y, "-", color=ctx.colour(e), label=eps_label(e))
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylabel("fraction of plastic bonds")
    a.set_xlabel(X_LABEL)
    cf = ctx.res.collapse_frac
    extra = rf" (own best $\beta = {cf.beta:.2f}$)" if cf else ""
    b.set_xlabel(rf"$(\phi - \phi_c)\,{EPS}^{{-\beta}}$,  $\beta = {ctx.beta:.2f}$" + extra)
    a.set_title("(a)", fontsize=10)
    b.set_title("(b)", fontsize=10)
    a.legend(fontsize=8)
    return fig


def fig10_bulk(ctx: Context):
    """Bulk solid: P/K against true volumetric strain per eps_p, slope-1 guide (Fig. 10)."""
    B = queries.bulk_curves(ctx.con, ctx.campaign)
    if not B:
        raise Skip("no bulk-solid compactions (scene kind bulk) in the database")
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    xs = []
    for e, (s, p) in B.items():
        x, y = positive(s, p)
        ax.plot(x, y, "-", color=ctx.colour(e), label=eps_label(e))
        xs.append(x)
    allx = np.concatenate(xs)
    if allx.size:
        guide(ax, allx.min(), allx.max(), 1.0, 1.0, 1.0, r"slope 1 ($P = K \epsilon_V$)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"true volumetric strain $\epsilon_V$")
    ax.set_ylabel(r"$P / K$")
    ax.legend(fontsize=8)
    return fig


def fig11_strain_moments(ctx: Context):
    """Mean, RMS and max |bond strain| against phi - phi_c with 3/2 and 1/beta guides (Fig. 11)."""
    S = queries.strain_moments(ctx.con, ctx.campaign)
    S = {e: v for e, v in S.items() if np.isfinite(v[1]).any() or np.isfinite(v[3]).any()}
    if not S:
        raise Skip("no bond-strain statistics in the measurements")
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    names = (r"$|\bar\epsilon|$", r"RMS bond strain", r"max $|\epsilon|$")
    slopes = (1.5, 1.5, 1.0 / ctx.beta)
    labels = ("3/2", "3/2", rf"$1/\beta = {1.0 / ctx.beta:.2f}$")
    for k, ax in enumerate(axes):
        xs, ys = [], []
        for e, cols in S.items():
            x, y = positive(cols[0] - ctx.phi_c, np.abs(cols[1 + k]))
            ax.plot(x, y, "o-", ms=3, color=ctx.colour(e), label=eps_label(e))
            xs.append(x), ys.append(y)
        an = geo_anchor(xs, ys)
        if an:
            allx = np.concatenate(xs)
            guide(ax, allx.min(), allx.max(), an[0], an[1], slopes[k], labels[k])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(X_LABEL)
        ax.set_ylabel(names[k])
        ax.set_title(f"({'abc'[k]})", fontsize=10)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


FIGURES = [
    ("fig02_packing", fig02_packing),
    ("fig03_pressure", fig03_pressure),
    ("fig05_moduli", fig05_moduli),
    ("fig06_pressure_ratio", fig06_pressure_ratio),
    ("fig07_strain_elastic", fig07_strain_elastic),
    ("fig08_strain_eps_p", fig08_strain_eps_p),
    ("fig09_frac_plastic", fig09_frac_plastic),
    ("fig10_bulk", fig10_bulk),
    ("fig11_strain_moments", fig11_strain_moments),
]
