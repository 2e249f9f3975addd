# yaml-language-server: $schema=../schemas/campaign.schema.json
# The rate comparison of campaigns/accuracy.yaml (issue 24, item 4) on two
# more seeds: the same scene, protocol and measurements, every schedule
# variant, and each seed's equivalent runs (dt 0.0999 and the three skins,
# which change round-off only) for its own scatter floor. The other knobs
# (dt, Monte Carlo points and sampler) stay seed 1's, in accuracy.yaml.
#   grainpress run campaigns/accuracy-seeds.yaml --threads 1
#   tools/accuracy grainpress-work/accuracy-seeds/results.sqlite \
#       --replica protocol.dt=0.0999 --replica 'protocol.skin=*'
name: accuracy-seeds
description: >
  The rate schedules of the accuracy study (fixed, ramps, adaptive) on
  seeds 2 and 3, with each seed's equivalent runs.

scene:
  grains:
    count: 8
    radius: 3.0            # d (paper: 10 d)
    jamming:
      expansion: 1.0002

effects: [bonds, plasticity, contacts, contact_cubic, damping]

sweep:
  eps_p: [0.05]
  seeds: [2, 3]
  combine: one_at_a_time   # every parameter alone, the rest as written below
  parameters:
    protocol.dt: [0.0999]                       # an equivalent run (base 0.1)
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
