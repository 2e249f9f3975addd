# What accuracy costs (issue 6): one knob at a time around the paper's
# settings, on a reduced scene (16 grains of R = 4 d, about 5,300 particles).
# tools/accuracy compares every run with the finest reference and prints
# error against wall time. Elastic limit (eps_p = 1.0) and one plastic value.
name: accuracy
description: >
  Accuracy against cost: timestep, strain rate (constant and the paper's
  ramp), Monte Carlo points and sampler, neighbour skin.

scene:
  grains:
    count: 16
    radius: 4.0
    jamming:
      expansion: 1.0002

sweep:
  eps_p: [1.0, 0.05]
  seeds: [1]
  combine: one_at_a_time   # every parameter alone, the rest as written below
  parameters:
    protocol.dt: [0.025, 0.05, 0.2]            # tau (base 0.1, the paper's)
    protocol.schedule:                          # 1/tau
      - [{rate: 1.0e-3}]
      - [{rate: 1.0e-4}]
      - [{rate: 1.0e-5}]
      - [{rate: 1.0e-6}]
      # the paper's ramp, started at 1e-9
      - [{rate: 1.0e-9, until_strain: 5.0e-4}, {rate: 1.0e-8, until_strain: 2.0e-3},
         {rate: 1.0e-7, until_strain: 1.0e-2}, {rate: 1.0e-6}]
    measure.phi.points: [1.0e4, 1.0e5, 1.0e7]  # base 1e6
    measure.phi.sampler: [sobol]                # base random
    protocol.skin: [0.1, 0.2, 0.5, 1.0]         # d (base 0.3)

protocol:
  dt: 0.1
  skin: 0.3
  # Base: the reduced paper ramp of paper-small.yaml.
  schedule:
    - {rate: 1.0e-7, until_strain: 5.0e-4}
    - {rate: 1.0e-6, until_strain: 3.0e-3}
    - {rate: 1.0e-5}
  stop:
    phi: 0.99
  thermo_every: 1000

measure:
  # Near jamming, mid-range, and the dense end (issue 6's hard cases).
  targets: [0.61, 0.65, 0.75, 0.90, 0.98]
  phi:
    points: 1.0e6
  moduli: {}
  strains:
    bins: 200
    range: [-0.3, 0.3]

checkpoint:
  every_seconds: 600
  keep: 2
