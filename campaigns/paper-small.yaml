# yaml-language-server: $schema=../schemas/campaign.schema.json
# The paper's study reduced so that it runs in a session, both with and
# without shared trajectories: 64 grains of R = 3 d (about 140 particles
# each, ~9,000 in all; the paper: 10 d, 5,137 each) and rates 10 to 3,000
# times faster than the paper's. Chosen so the paper's trends still show:
# the elastic limit's P ~ (phi - phi_c)^{3/2} near jamming, the softening of
# P and K_P with decreasing eps_p, G_P nearly independent of it, and the
# collapse of the plastic fraction. Finite-size effects are larger (phi_c
# shifts, more scatter near jamming): see docs/studies/paper-small.md.
#
# The builder's packing starts at phi ~ 0.41 (the grains' bumpy hulls
# nest before they press), so the schedule is keyed to phi, not strain: a
# fast approach, the slowest rate just below jamming (phi_c ~ 0.56 for
# these grains), then 1e-5. Stopped at phi 0.95: above it phi saturates
# and each 0.01 costs ~5e4 steps more (the R = 4 d run of 2026-12-16).
# Steps to phi 0.95, measured 2026-12-16: 366k (elastic), 441k (eps_p
# 0.1), 533k (0.05), 646k (0.02); 0.01 stops at the strain cap below
# (~700k). Wall times with and without shared trajectories: docs/campaigns.md.
name: paper-small
description: >
  Reduced paper study: 64 grains of R = 3 d, eps_p from 0.01 to 1.0,
  3e-6 near jamming, 1e-5 above, to phi 0.95.

scene:
  grains:
    count: 64
    radius: 3.0            # d
    jamming:
      expansion: 1.0002

sweep:
  eps_p: [1.0, 0.1, 0.05, 0.02, 0.01]
  seeds: [1]

protocol:
  dt: 0.1
  # Per-edge true strain rates, 1/tau. Measured steps per stage (elastic):
  # 9e3, 1.8e4, 5.4e4, then 2.8e5.
  schedule:
    - {rate: 1.0e-4, until_phi: 0.50}   # the hulls nest; the largest bond
                                        # strain peaks at 0.011 here, so at
                                        # eps_p 0.01 a few bonds (0.016%) yield
    - {rate: 1.0e-5, until_phi: 0.545}
    - {rate: 3.0e-6, until_phi: 0.57}   # through jamming
    - {rate: 1.0e-5}
  stop:                    # the first reached
    phi: 0.95
    # eps_p = 0.01 saturates at phi 0.945 (P/E_eff > 1 there): it stops at
    # a per-edge strain of 0.75 instead, every other eps_p reaches phi 0.95
    # first (at <= 0.68)
    volumetric_strain: 2.25
  thermo_every: 1000

measure:
  targets: [0.57, 0.58, 0.59, 0.60, 0.62, 0.65, 0.70, 0.80, 0.90, 0.94]
  phi:
    points: 1.0e+6         # +-0.0005 in phi: enough at these sizes, 10x cheaper than 1e7
  moduli: {}               # the paper's probe strains
  strains:
    bins: 200
    range: [-0.3, 0.3]
  snapshot: true           # a LAMMPS dump per target: Fig. 2

checkpoint:
  every_seconds: 300
  keep: 3
