# yaml-language-server: $schema=../schemas/campaign.schema.json
# The paper's study at full scale (Clemmer & Lechman, "Onset and impact of
# plastic deformation in granular compaction"): 1,024 grains of R = 10 d
# (5,137 particles each, 5.3 million particles), compacted from the verge of
# jamming to nearly full density at yield strains eps_p from 0.01 to 1.0.
# It needs a cluster (mpirun -np N grainpress run campaigns/paper.yaml); it
# must validate and plan anywhere.
name: paper
description: >
  Full-scale paper study: pressure, moduli and bond-strain distributions
  against phi for eps_p from 0.01 (soft) to 1.0 (elastic limit).

scene:
  grains:
    count: 1024
    radius: 10.0           # d: 5,137 particles per grain at 1.23 / d^3
    smooth: true           # the paper's "smoother model"
    solid:
      phi_insert: 0.65     # gives K = 1.275 k/d, 15.1 bonds per particle
      bond_cutoff: 1.5     # d
    jamming:
      pressure: 1.0e-6     # DEM packing of spheres just jammed
      # Break every contact, but only just: at 1e-9 per tau each 1e-4 of
      # strain costs 1e6 steps.
      expansion: 1.0002

effects: [bonds, plasticity, contacts, contact_cubic, damping]

model:
  cap: r0                  # LAMMPS bpm/spring/plastic, which made the paper's data

sweep:
  # The values of the paper's figures: 1.0 and 0.5 are elastic in practice.
  eps_p: [1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01]
  seeds: [1]

# All eps_p follow the elastic run until the first bond yields: computed once.
share_trajectories: true

protocol:
  dt: 0.1                  # tau, the paper's
  skin: 0.3                # d
  # "Initially the true strain rate is very small, 1e-9 / tau, but is
  # regularly increased until reaching 1e-6 / tau": one decade per segment,
  # each segment about 1e5 to 5e5 tau. phi rises as exp(3 strain), so the
  # 1e-9 segment covers phi - phi_c up to ~1e-3 and the 1e-6 one the dense end.
  schedule:
    - {rate: 1.0e-9, until_strain: 5.0e-4}
    - {rate: 1.0e-8, until_strain: 2.0e-3}
    - {rate: 1.0e-7, until_strain: 1.0e-2}
    - {rate: 1.0e-6}
  stop:
    phi: 0.99              # nearly fully dense
  thermo_every: 10000      # steps (about 9e6 steps in all)

measure:
  # Spaced in phi - phi_c (phi_c = 0.5992) from 1e-3 to 0.39, as the paper's
  # log axes; 0.61 is where the paper's Fig. 5(a) distributions are taken.
  targets: [0.6002, 0.6012, 0.6042, 0.61, 0.62, 0.65, 0.70, 0.75, 0.80, 0.85, 0.90, 0.95, 0.98]
  phi:
    points: 1.0e+7         # the paper's Monte Carlo count
    sampler: random
  moduli:
    bulk_strain: 6.0e-4    # the paper: 0.06 % compaction for K_P
    shear_strain: 4.0e-4   # the paper: 0.04 % shear for G_P
  strains:
    bins: 400
    spacing: linear
    range: [-0.3, 0.3]
  snapshot: false          # 5.3 million particles per snapshot: ask for it when needed

checkpoint:
  every_seconds: 1800      # a lost half hour at most
  every_strain: 0.005
  keep: 3
