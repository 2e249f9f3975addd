# yaml-language-server: $schema=../schemas/campaign.schema.json
# Quick start: the paper's study in miniature, done in under two minutes on
# 2 cores. This is what the README's main command runs:
#   grainpress run campaigns/quickstart.yaml
# Eight grains of radius 3 d (about 140 particles each, ~1,100 in all) are far
# too few for the paper's numbers, but every stage runs: scene build, shared
# elastic start, compaction through the targets, phi, moduli, histograms.
name: quickstart
description: >
  Eight small grains compacted at three yield strains (elastic, moderate,
  soft), measured at three packing fractions.

scene:
  grains:
    count: 8
    radius: 3.0          # R, d (the paper: 10 d)

# The paper's model (every default of `model:` is the paper's): listed here
# so the file shows what runs.
effects: [bonds, plasticity, contacts, contact_cubic, damping]

sweep:
  eps_p: [1.0, 0.1, 0.03]   # 1.0 is never reached: the elastic limit
  seeds: [1]

protocol:
  dt: 0.1                # tau, the paper's
  # Per-edge true strain rates, 1/tau. The paper creeps at 1e-9 near jamming;
  # here 2e-5 then 1e-4, 100 to 1000 times faster than its final 1e-6, so the
  # whole compaction is about 2e4 steps.
  schedule:
    - {rate: 2.0e-5, until_strain: 0.01}
    - {rate: 1.0e-4}     # until the stop condition
  stop:
    phi: 0.9
  thermo_every: 200      # steps

measure:
  targets: [0.65, 0.75, 0.85]
  phi:
    points: 100000       # 1e5 MC points: phi to about +-0.002 (the paper: 1e7)
  moduli: {}             # the paper's probe strains (6e-4 and 4e-4)
  strains:
    bins: 100
  snapshot: true         # one LAMMPS dump per target, for OVITO

checkpoint:
  every_seconds: 30
  keep: 2
