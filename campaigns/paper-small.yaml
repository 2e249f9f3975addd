# The paper's study reduced: 64 grains of
# R = 4 d (about 330 particles each, 21,000 in all) and a schedule 10 times
# faster than the paper's at each stage. Chosen so the paper's trends still
# show: the elastic limit's P ~ (phi - phi_c)^{3/2} near jamming, the
# softening of P and K_P with decreasing eps_p, and G_P nearly independent of
# it. Finite-size effects are larger (phi_c shifts, more scatter near jamming).
# Cost, measured 2026-12-16: the elastic run needs 564k steps to phi 0.99
# (phi saturates above 0.95), ~1.2e10 particle-steps, about an hour of one
# core unloaded; with shared trajectories the campaign is several
# core-hours. The builder starts at phi 0.435, so the slow 1e-7 and 1e-6
# stages below run before jamming, not at it (see README).
name: paper-small
description: >
  Reduced paper study: 64 grains of R = 4 d, eps_p from 0.01 to 1.0, rates
  1e-7 to 1e-5.

scene:
  grains:
    count: 64
    radius: 4.0            # d
    jamming:
      expansion: 1.0002

sweep:
  eps_p: [1.0, 0.1, 0.05, 0.02, 0.01]
  seeds: [1]

protocol:
  dt: 0.1
  # Per job: 5e4 + 2.5e4 steps, then ~4.9e5 or more at 1e-5 (measured).
  schedule:
    - {rate: 1.0e-7, until_strain: 5.0e-4}
    - {rate: 1.0e-6, until_strain: 3.0e-3}
    - {rate: 1.0e-5}
  stop:
    phi: 0.99
  thermo_every: 1000

measure:
  targets: [0.605, 0.61, 0.62, 0.65, 0.70, 0.80, 0.90, 0.95, 0.98]
  phi:
    points: 1.0e6          # +-0.0005 in phi: enough at these sizes, 10x cheaper than 1e7
  moduli: {}               # the paper's probe strains
  strains:
    bins: 200
    range: [-0.3, 0.3]

checkpoint:
  every_seconds: 300
  keep: 3
