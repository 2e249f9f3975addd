"""Synthetic curves with known phi_c, beta and decay slope, for the analysis tests
and the synthetic results database. Dimensionless; pressures in k/d."""
import numpy as np

PHI_C = 0.6013     # deliberately not the paper's 0.5992, so a test cannot pass by default
BETA = 1.25        # not the paper's 1.3 either
DECAY = -0.5       # asymptotic slope of P/P_elastic after onset
U0 = 0.8           # onset scale in u = (phi - phi_c) eps_p^-beta
M = 4.0            # sharpness of the crossover
A = 0.9            # P/E_eff = A (phi - phi_c)^{3/2} near jamming
X_BREAK = 0.25     # above ~0.3 X_BREAK the elastic curve steepens (phi -> 1)
EPS_P = [1.0, 0.1, 0.05, 0.02, 0.01]


def ratio(x, eps_p, beta=BETA):
    """P/P_elastic: 1 before onset, then ~ u^DECAY."""
    u = x * eps_p ** -beta
    return (1.0 + (u / U0) ** M) ** (DECAY / M)


def elastic(x):
    """P_elastic/E_eff: the 3/2 law near jamming, steeper towards phi = 1."""
    x = np.asarray(x, float)
    return A * np.clip(x, 0, None) ** 1.5 * (1.0 + (x / X_BREAK) ** 2)


def frac_plastic(x, eps_p, beta=BETA):
    """Fraction of plastic bonds: a function of u alone, rising after onset."""
    u = x * eps_p ** -beta
    return 0.3 * (u / U0) ** 3 / (1.0 + (u / U0) ** 3)


def phi_grid(n=160, x_min=3e-4, x_max=0.39, n_below=12):
    """Packing fractions log-spaced in phi - phi_c, plus a few below jamming."""
    below = PHI_C - np.linspace(0.02, 1e-3, n_below)
    return np.concatenate((below, PHI_C + np.logspace(np.log10(x_min), np.log10(x_max), n)))


def pressure(phi, eps_p, rng, noise=0.01, floor=1e-9):
    """P/E_eff with relative Gaussian noise `noise`; below jamming a tiny
    positive floor with noise (the pre-jamming rattle)."""
    x = phi - PHI_C
    p = np.where(x > 0, elastic(np.clip(x, 1e-12, None)) * ratio(np.clip(x, 1e-12, None), eps_p), 0.0)
    if eps_p >= 1.0:
        p = np.where(x > 0, elastic(np.clip(x, 1e-12, None)), 0.0)
    p = p * (1.0 + noise * rng.standard_normal(p.shape))
    return np.where(x > 0, p, floor * np.abs(rng.standard_normal(p.shape)))
