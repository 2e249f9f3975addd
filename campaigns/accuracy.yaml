# yaml-language-server: $schema=../schemas/campaign.schema.json
# What accuracy costs (issue 6): one knob at a time around the paper's
# settings, on a reduced scene. tools/accuracy compares every run with the
# finest reference of its knob and prints error against wall time;
# docs/studies/accuracy.md shows the result on a 2-core VM.
#
# Sized for about 25 minutes of one core; measured 2026-12-16 on the 2-core
# VM with the other core busy: 1,745 s of job wall time (150-275 ns per
# particle-step for this scene of 1,112 particles, as the load changed), and
# 453 s more for the paper's ramp, added later (171 ns per particle-step):
#  - 8 grains of R = 3 d, one plastic yield strain (eps_p = 0.05: elastic
#    near jamming, about 6% of the bonds plastic at phi = 0.8), stop at
#    phi = 0.85. A larger scene or a second eps_p doubles the cost.
#  - The builder starts this scene at phi = 0.40, far below jamming (about
#    0.555 here), not at the jammed packing expanded by jamming.expansion
#    (not an option of the builder yet). Every schedule therefore starts with
#    the same approach: 1e-4 to strain 0.03 (phi ~ 0.44, no grain touches
#    another), 1e-5 to strain 0.08 (phi ~ 0.515, still before grains press on
#    each other), then the rate under test. `grainpress plan` assumes the
#    packing starts near jamming and underestimates these jobs about 3x.
#  - Rates 1e-3 to 1e-6 per tau after the approach. The paper's ramp starts
#    at 1e-9: its 1e-9 and 1e-8 stages alone (strain 2e-3) are 6.5e6 steps,
#    about 22 minutes on this scene, and its 1e-6 tail doubles that: not
#    affordable here. What runs instead is a ramp of the same kind, slowest
#    through the onset of jamming: 1e-6 to phi 0.545, 1e-7 to phi 0.56, 1e-6
#    to phi 0.60, then the base 1e-5 (the until_phi ends are judged on the
#    2e4-point phi of the time-series rows, +-0.0035).
#  - The paper's own ramp, shortened to 1e5 steps a stage: the base's 1e-5 to
#    phi 0.545 (just below jamming), then 1e-9, 1e-8 and 1e-7 for 1e5 steps
#    each (for_strain 1e-5, 1e-4, 1e-3 from the row that crossed phi 0.545:
#    1.11e-3 of per-edge strain in all, phi up by 0.3%), then the paper's
#    final 1e-6 to the stop: 2.34e6 steps in all. Measured: the first row to
#    read 0.545 did so on the noise of the tracked phi, at step 65,800,
#    where phi is 0.5395 +- 0.0001 (mean of the 1,000 rows of the 1e-9
#    stage): the slow stages ran at phi 0.540-0.542, before grains press on
#    each other.
#  - The adaptive rate (issue 24): after the same approach, the rate from
#    the inertial number I = rate d sqrt(rho / P) at each row, at I = 1e-3
#    3e-4 and 1e-4, within 1e-7 and 1e-4 per tau; beside them
#    paper-small's schedule (keyed to phi, 3e-6 through jamming). Run
#    2026-12-24 with seeds 2 and 3 (accuracy-seeds.yaml; docs/studies/
#    accuracy.md, "The comparison"): I = 1e-3 is as close to the paper's
#    ramp as equally slow schedules are, in 2.5-10x fewer particle-steps,
#    but for P near phi 0.70 on seed 1 (+26%); I = 3e-4 and 1e-4 spend ~90%
#    of their steps at rate_min near jamming and cost more than the ramp.
#  - dt 0.0999 is the base within 0.1% in dt (its dt^2 error differs by
#    0.2%) on a trajectory that is not the same bits: its difference from the
#    base is the scatter between equivalent runs, the noise floor every other
#    error is judged against. The skins turned out to be such runs too (they
#    change the summation order, not the physics): tools/accuracy DB
#    --replica protocol.dt=0.0999 --replica 'protocol.skin=*'.
#  - measure.phi.points and measure.phi.sampler change only the measurement
#    jobs: these variants share the base's compaction and measure its target
#    states again (their rows are keyed by the measurement job's id).
name: accuracy
description: >
  Accuracy against cost: timestep, strain rate (constant and a ramp through
  jamming), neighbour skin, Monte Carlo points and sampler, on 8 grains of
  R = 3 d.

scene:
  grains:
    count: 8
    radius: 3.0            # d (paper: 10 d)
    jamming:
      expansion: 1.0002

effects: [bonds, plasticity, contacts, contact_cubic, damping]

sweep:
  eps_p: [0.05]
  seeds: [1]
  combine: one_at_a_time   # every parameter alone, the rest as written below
  parameters:
    protocol.dt: [0.025, 0.05, 0.0999, 0.2]     # tau (base 0.1, the paper's)
    protocol.schedule:                          # per-edge true strain rates, 1/tau
      - [{rate: 1.0e-4, until_strain: 0.03}, {rate: 1.0e-5, until_strain: 0.08}, {rate: 1.0e-3}]
      - [{rate: 1.0e-4, until_strain: 0.03}, {rate: 1.0e-5, until_strain: 0.08}, {rate: 1.0e-4}]
      - [{rate: 1.0e-4, until_strain: 0.03}, {rate: 1.0e-5, until_strain: 0.08}, {rate: 1.0e-6}]
      # a ramp through jamming (the paper's ramp from 1e-9 is not affordable, above)
      - [{rate: 1.0e-4, until_strain: 0.03}, {rate: 1.0e-5, until_strain: 0.08},
         {rate: 1.0e-6, until_phi: 0.545}, {rate: 1.0e-7, until_phi: 0.56},
         {rate: 1.0e-6, until_phi: 0.60}, {rate: 1.0e-5}]
      # the paper's ramp after the approach to phi 0.545 (above): 1e-9, 1e-8,
      # 1e-7 for 1e5 steps each (for_strain = rate x dt x 1e5), then 1e-6
      - [{rate: 1.0e-4, until_strain: 0.03}, {rate: 1.0e-5, until_phi: 0.545},
         {rate: 1.0e-9, for_strain: 1.0e-5}, {rate: 1.0e-8, for_strain: 1.0e-4},
         {rate: 1.0e-7, for_strain: 1.0e-3}, {rate: 1.0e-6}]
      # the adaptive rate after the approach (issue 24) at two inertial
      # numbers: at 1e-7 while the grains do not press on each other (P ~ 0),
      # up to 1e-4 as P builds; I = 1e-4 is about 1e-5 per tau at phi 0.8
      - [{rate: 1.0e-4, until_strain: 0.03}, {rate: 1.0e-5, until_strain: 0.08},
         {adaptive: {inertial_number: 1.0e-3, rate_min: 1.0e-7, rate_max: 1.0e-4}}]
      - [{rate: 1.0e-4, until_strain: 0.03}, {rate: 1.0e-5, until_strain: 0.08},
         {adaptive: {inertial_number: 3.0e-4, rate_min: 1.0e-7, rate_max: 1.0e-4}}]
      - [{rate: 1.0e-4, until_strain: 0.03}, {rate: 1.0e-5, until_strain: 0.08},
         {adaptive: {inertial_number: 1.0e-4, rate_min: 1.0e-7, rate_max: 1.0e-4}}]
      # campaigns/paper-small.yaml's schedule (keyed to phi: 3e-6 through jamming)
      - [{rate: 1.0e-4, until_phi: 0.50}, {rate: 1.0e-5, until_phi: 0.545},
         {rate: 3.0e-6, until_phi: 0.57}, {rate: 1.0e-5}]
    measure.phi.points: [1.0e+4, 1.0e+5, 1.0e+7]  # base 1e6
    measure.phi.sampler: [sobol]                # base random
    protocol.skin: [0.1, 0.5, 1.0]              # d (base 0.3)

protocol:
  dt: 0.1                  # tau, the paper's
  skin: 0.3                # d
  # Base: the approach, then 1e-5 (ten times the paper's final 1e-6).
  schedule:
    - {rate: 1.0e-4, until_strain: 0.03}
    - {rate: 1.0e-5, until_strain: 0.08}
    - {rate: 1.0e-5}
  stop:
    phi: 0.85
  thermo_every: 100        # steps: 24 rows for the 1e-3 run, 2,000 for the base

measure:
  # Just above jamming (phi_c ~ 0.555 for this scene), mid-range, dense.
  targets: [0.57, 0.58, 0.60, 0.65, 0.70, 0.80]
  phi:
    points: 1.0e+6         # +-0.0005
  moduli: {}               # the paper's probe strains
  strains:
    bins: 200
    range: [-0.3, 0.3]

checkpoint:
  every_seconds: 600
  keep: 2
