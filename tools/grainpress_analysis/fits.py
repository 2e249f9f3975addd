"""The paper's fits, on plain numpy arrays (no database here, so they can be tested
on synthetic curves and reused from pandas).

Definitions (see tools/PLOTS.md for the longer version):
  phi_c       the packing fraction at jamming: the phi_c for which the local
              log-slope d log P / d log(phi - phi_c) of the elastic curve stays
              within `tol` of 3/2 over the widest range (in decades of phi - phi_c).
  P_elastic   a linear spline through the elastic-limit curve P(phi, eps_p = 1).
  phi*        where P/P_elastic first drops below `threshold` (and stays below
              for the next `confirm` points), interpolated in log(phi - phi_c).
  beta        the exponent that best collapses curves y(phi - phi_c) of several
              eps_p onto one function of u = (phi - phi_c) eps_p^-beta: it
              minimises the overlap-weighted mean squared difference of log10 y
              between every pair of curves.
  decay slope d log(P/P_elastic) / d log u after the onset, fitted on the
              collapsed data where P/P_elastic <= `max_ratio`.
All packing fractions and strains are dimensionless; P in any consistent unit.
"""
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence, Tuple

import numpy as np


# ---------------------------------------------------------------------------
# curves

def clean_curve(x, y) -> Tuple[np.ndarray, np.ndarray]:
    """Sorted by x, NaNs dropped, repeated x averaged (seeds pooled on one grid)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size == 0:
        return x, y
    ux, inv = np.unique(x, return_inverse=True)
    if ux.size == x.size:
        order = np.argsort(x, kind="stable")
        return x[order], y[order]
    sums = np.bincount(inv, weights=y)
    counts = np.bincount(inv)
    return ux, sums / counts


def local_log_slope(lx: np.ndarray, ly: np.ndarray, half_width: float) -> np.ndarray:
    """Least-squares slope of ly against lx in the window |lx - lx[i]| <= half_width
    around every point (lx increasing); NaN where the window holds fewer than 3
    points. Cumulative sums make it O(n log n)."""
    n = lx.size
    if n == 0:
        return np.empty(0)
    lo = np.searchsorted(lx, lx - half_width, side="left")
    hi = np.searchsorted(lx, lx + half_width, side="right")
    # shift to the window's own centre for round-off (sums of lx^2 over large offsets)
    c = lx.mean()
    X, Y = lx - c, ly
    s = lambda a: np.concatenate(([0.0], np.cumsum(a)))
    S1, Sx, Sy, Sxx, Sxy = s(np.ones(n)), s(X), s(Y), s(X * X), s(X * Y)
    m = S1[hi] - S1[lo]
    sx, sy = Sx[hi] - Sx[lo], Sy[hi] - Sy[lo]
    sxx, sxy = Sxx[hi] - Sxx[lo], Sxy[hi] - Sxy[lo]
    den = m * sxx - sx * sx
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = (m * sxy - sx * sy) / den
    slope[(m < 3) | ~(den > 1e-14 * np.maximum(m * sxx, 1e-300))] = np.nan
    return slope


def longest_run(ok: np.ndarray, lx: np.ndarray) -> Tuple[float, int, int]:
    """Longest run of consecutive True in ok, measured in lx units (decades):
    (length, first index, last index); (0, -1, -1) if none."""
    best = (0.0, -1, -1)
    start = None
    for i, good in enumerate(np.append(ok, False)):
        if good and start is None:
            start = i
        elif not good and start is not None:
            length = lx[i - 1] - lx[start]
            if length > best[0] or (best[1] < 0 and i - 1 >= start):
                best = (float(length), start, i - 1)
            start = None
    return best


# ---------------------------------------------------------------------------
# phi_c

@dataclass
class PhiCFit:
    phi_c: float            # packing fraction at jamming
    phi_c_err: float        # half-width of the phi_c interval whose range is >= 95% of the best
    x_lo: float             # range of phi - phi_c where the log-slope is within tol of the exponent
    x_hi: float
    decades: float          # log10(x_hi / x_lo)
    amplitude: float        # A in P = A (phi - phi_c)^exponent, least squares in log over the range
    n_points: int           # points in the range
    exponent: float = 1.5
    tol: float = 0.15


def fit_phi_c(phi, P, exponent: float = 1.5, tol: float = 0.15, half_width: float = 0.15,
              n_grid: int = 1500) -> Optional[PhiCFit]:
    """phi_c maximising the width (decades of phi - phi_c) of the contiguous range
    where the local log-slope of P (windows of +-half_width decades) stays
    within tol of `exponent`. Only P > 0 enters. None if fewer than 5 points."""
    phi, P = clean_curve(phi, P)
    keep = P > 0
    phi, P = phi[keep], P[keep]
    if phi.size < 5:
        return None
    ly = np.log10(P)
    span = phi[-1] - phi[0]
    # candidates from well below the first point up to the median point (so at
    # least half of the curve is always above phi_c)
    hi = phi[phi.size // 2]
    lo = phi[0] - max(0.25 * span, 0.02)

    def score(c):
        sel = phi > c
        lx = np.log10(phi[sel] - c)
        s = local_log_slope(lx, ly[sel], half_width)
        ok = np.abs(s - exponent) <= tol
        length, i0, i1 = longest_run(ok, lx)
        return length, sel, i0, i1

    def scan(cands):
        return np.array([score(c)[0] for c in cands])

    cands = np.linspace(lo, hi, n_grid, endpoint=False)
    scores = scan(cands)
    # refine around the best coarse candidates
    step = cands[1] - cands[0]
    best = cands[np.argmax(scores)]
    fine = np.linspace(best - 10 * step, best + 10 * step, 201)
    fine = fine[(fine >= lo) & (fine < hi)]
    cands = np.concatenate((cands, fine))
    scores = np.concatenate((scores, scan(fine)))
    if scores.max() <= 0:
        return None
    near = cands[scores >= 0.95 * scores.max()]
    top = cands[scores >= scores.max() - 1e-12]
    phi_c = float(np.median(top))
    length, sel, i0, i1 = score(phi_c)
    if i0 < 0:
        c_best = cands[np.argmax(scores)]
        phi_c = float(c_best)
        length, sel, i0, i1 = score(phi_c)
    x = phi[sel] - phi_c
    xr, yr = x[i0:i1 + 1], P[sel][i0:i1 + 1]
    amp = float(10 ** np.mean(np.log10(yr) - exponent * np.log10(xr)))
    return PhiCFit(phi_c=phi_c, phi_c_err=float(0.5 * (near.max() - near.min())),
                   x_lo=float(xr[0]), x_hi=float(xr[-1]), decades=float(length),
                   amplitude=amp, n_points=int(xr.size), exponent=exponent, tol=tol)


# ---------------------------------------------------------------------------
# P / P_elastic and phi*

def elastic_spline(phi_e, P_e) -> Callable[[np.ndarray], np.ndarray]:
    """Linear spline through the elastic-limit curve; NaN outside its range."""
    xe, ye = clean_curve(phi_e, P_e)

    def f(phi):
        phi = np.asarray(phi, dtype=float)
        out = np.interp(phi, xe, ye) if xe.size else np.full(phi.shape, np.nan)
        out = np.where((phi < xe[0]) | (phi > xe[-1]), np.nan, out) if xe.size else out
        return out
    return f


def pressure_ratio(phi, P, elastic: Callable, phi_c: float, x_min: float = 2e-3
                   ) -> Tuple[np.ndarray, np.ndarray]:
    """(phi - phi_c, P / P_elastic) for phi - phi_c >= x_min where P_elastic > 0."""
    phi, P = clean_curve(phi, P)
    pe = elastic(phi)
    x = phi - phi_c
    ok = np.isfinite(pe) & (pe > 0) & (x >= x_min) & (x > 0)
    return x[ok], P[ok] / pe[ok]


def first_drop_below(x, r, threshold: float = 0.9, confirm: int = 2) -> Optional[float]:
    """x where r first falls below threshold and stays below for the next
    `confirm` points (as many as exist), interpolated in log x between the last
    point above and the first below. None if never."""
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    below = r < threshold
    for i in np.flatnonzero(below):
        if not below[i:i + 1 + confirm].all():
            continue
        if i == 0:
            return float(x[0])
        x0, x1, r0, r1 = x[i - 1], x[i], r[i - 1], r[i]
        t = (r0 - threshold) / (r0 - r1) if r0 != r1 else 1.0
        return float(10 ** (np.log10(x0) + t * (np.log10(x1) - np.log10(x0))))
    return None


# ---------------------------------------------------------------------------
# collapse

@dataclass
class Collapse:
    beta: float          # best exponent
    beta_err: float      # its uncertainty (see `method`)
    residual: float      # rms difference of log10 y between overlapping curves at beta
    n_points: int        # data points inside the compared overlaps
    method: str          # how beta_err was obtained
    betas: np.ndarray = field(repr=False, default=None)    # scanned exponents
    spreads: np.ndarray = field(repr=False, default=None)  # spread at each


def _prepare(curves):
    out = []
    for eps_p, x, y in curves:
        x, y = clean_curve(x, y)
        ok = (x > 0) & (y > 0)
        if ok.sum() >= 2:
            out.append((float(eps_p), np.log10(x[ok]), np.log10(y[ok])))
    return out


def collapse_spread(prepared, beta: float, n_grid: int = 48, min_overlap: float = 0.2
                    ) -> Tuple[float, int]:
    """Overlap-weighted mean squared difference of log10 y between every pair of
    curves plotted against log10 u = log10 x - beta log10 eps_p, and the number
    of data points inside the overlaps. inf if no pair overlaps by min_overlap decades."""
    lus = [(lx - beta * np.log10(e), ly) for e, lx, ly in prepared]
    total = weight = 0.0
    inside = np.zeros(len(lus), dtype=int)
    for i in range(len(lus)):
        for j in range(i + 1, len(lus)):
            ui, yi = lus[i]
            uj, yj = lus[j]
            lo, hi = max(ui[0], uj[0]), min(ui[-1], uj[-1])
            if hi - lo < min_overlap:
                continue
            g = np.linspace(lo, hi, n_grid)
            d = np.interp(g, ui, yi) - np.interp(g, uj, yj)
            total += np.mean(d * d) * (hi - lo)
            weight += hi - lo
            inside[i] = max(inside[i], np.count_nonzero((ui >= lo) & (ui <= hi)))
            inside[j] = max(inside[j], np.count_nonzero((uj >= lo) & (uj <= hi)))
    if weight == 0:
        return np.inf, 0
    return total / weight, int(inside.sum())


def _best_beta(prepared, lo, hi, coarse_step=0.02, fine_step=0.002):
    betas = np.arange(lo, hi + 0.5 * coarse_step, coarse_step)
    spreads = np.array([collapse_spread(prepared, b)[0] for b in betas])
    if not np.isfinite(spreads).any():
        return None, betas, spreads
    b0 = betas[np.nanargmin(np.where(np.isfinite(spreads), spreads, np.nan))]
    fine = np.arange(b0 - 2 * coarse_step, b0 + 2 * coarse_step + 0.5 * fine_step, fine_step)
    fs = np.array([collapse_spread(prepared, b)[0] for b in fine])
    k = int(np.argmin(fs))
    best = fine[k]
    # parabola through the minimum and its neighbours, if they bracket it
    if 0 < k < fine.size - 1 and np.all(np.isfinite(fs[k - 1:k + 2])):
        y0, y1, y2 = fs[k - 1:k + 2]
        den = y0 - 2 * y1 + y2
        if den > 0:
            best = fine[k] + 0.5 * fine_step * (y0 - y2) / den
    order = np.argsort(np.concatenate((betas, fine)))
    return float(best), np.concatenate((betas, fine))[order], np.concatenate((spreads, fs))[order]


def fit_collapse(curves: Sequence[Tuple[float, np.ndarray, np.ndarray]], beta_range=(0.0, 3.0),
                 n_boot: int = 0, seed: int = 1) -> Optional[Collapse]:
    """beta collapsing curves [(eps_p, x, y), ...] onto one function of x eps_p^-beta.

    Uncertainty: with n_boot > 0, the standard deviation of beta over n_boot
    bootstrap resamples (points of each curve drawn with replacement). Otherwise
    from the curvature of the spread S(beta) at its minimum, treating
    N S / S_min as a chi^2 with N the number of compared points:
    beta_err = sqrt(2 S_min / (N S''))."""
    prepared = _prepare(curves)
    if len(prepared) < 2:
        return None
    best, betas, spreads = _best_beta(prepared, *beta_range)
    if best is None:
        return None
    s_min, n = collapse_spread(prepared, best)
    if n_boot > 0:
        rng = np.random.default_rng(seed)
        bs = []
        for _ in range(n_boot):
            res = []
            for e, lx, ly in prepared:
                k = np.sort(rng.integers(0, lx.size, lx.size))
                ux, uy = clean_curve(lx[k], ly[k])
                if ux.size >= 2:
                    res.append((e, ux, uy))
            b, _, _ = _best_beta(res, max(beta_range[0], best - 0.5), min(beta_range[1], best + 0.5))
            if b is not None:
                bs.append(b)
        err, method = (float(np.std(bs, ddof=1)) if len(bs) > 1 else np.nan), f"bootstrap ({len(bs)} resamples)"
    else:
        h = 0.01
        sp = collapse_spread(prepared, best + h)[0]
        sm = collapse_spread(prepared, best - h)[0]
        curv = (sp - 2 * s_min + sm) / (h * h)
        err = float(np.sqrt(2 * s_min / (max(n, 1) * curv))) if curv > 0 and n > 0 else np.nan
        method = "curvature of the spread"
    return Collapse(beta=best, beta_err=err, residual=float(np.sqrt(s_min)), n_points=n,
                    method=method, betas=betas, spreads=spreads)


# ---------------------------------------------------------------------------
# decay after onset

@dataclass
class PowerFit:
    slope: float
    slope_err: float     # standard error of the least-squares slope
    intercept: float     # log10 y at log10 u = 0
    n_points: int
    u_lo: float
    u_hi: float


def fit_power(u, y) -> Optional[PowerFit]:
    """Least-squares line through (log10 u, log10 y); None below 3 points or 0.1 decades."""
    u, y = np.asarray(u, float), np.asarray(y, float)
    ok = (u > 0) & (y > 0) & np.isfinite(u) & np.isfinite(y)
    u, y = u[ok], y[ok]
    if u.size < 3 or np.log10(u.max() / u.min()) < 0.1:
        return None
    lu, ly = np.log10(u), np.log10(y)
    A = np.vstack((lu, np.ones_like(lu))).T
    coef, res, _, _ = np.linalg.lstsq(A, ly, rcond=None)
    r = ly - A @ coef
    dof = max(u.size - 2, 1)
    s2 = float(r @ r) / dof
    var = s2 / np.sum((lu - lu.mean()) ** 2)
    return PowerFit(slope=float(coef[0]), slope_err=float(np.sqrt(var)), intercept=float(coef[1]),
                    n_points=int(u.size), u_lo=float(u.min()), u_hi=float(u.max()))


def fit_decay(curves: Sequence[Tuple[float, np.ndarray, np.ndarray]], beta: float,
              max_ratio: float = 0.6) -> Optional[PowerFit]:
    """Slope of log10(P/P_elastic) against log10 u, u = x eps_p^-beta, pooled over
    the curves, on the points with P/P_elastic <= max_ratio (well past the onset:
    for a crossover (1 + (u/u0)^m)^(s/m) with m >= 4 the local slope there is
    within 2% of its asymptote s)."""
    us, ys = [], []
    for e, x, r in curves:
        x, r = np.asarray(x, float), np.asarray(r, float)
        sel = r <= max_ratio
        us.append(x[sel] * e ** -beta)
        ys.append(r[sel])
    if not us:
        return None
    return fit_power(np.concatenate(us), np.concatenate(ys))
