# yaml-language-server: $schema=../schemas/campaign.schema.json
# The appendix of the reduced study (campaigns/paper-small.yaml): the bulk
# solid the grains are cut from, compacted for Fig. 10 (P/K against true
# volumetric strain). A 12 d cube (~2,100 particles; the paper: 50 d) at
# 1e-5 per tau (the paper: 1e-6, and it found 1e-5 virtually the same; so
# did the accuracy study) to a true volumetric strain of 0.3 (the paper:
# 0.6), past yield for every eps_p below 0.1. 1e5 steps per job, a few
# minutes in all. Run it into the grains' database:
#   grainpress run campaigns/paper-small-bulk.yaml --db <paper-small's results.sqlite>
name: paper-small-bulk
description: >
  Bulk solid of the reduced study: 12 d cube, rate 1e-5, pressure against
  true volumetric strain up to 0.3 for the eps_p of paper-small.

scene:
  bulk:
    side: 12.0             # d
    solid:
      phi_insert: 0.65
      bond_cutoff: 1.5

effects: [bonds, plasticity, contacts, contact_cubic, damping]

sweep:
  eps_p: [1.0, 0.1, 0.05, 0.02, 0.01]

protocol:
  dt: 0.1
  schedule:
    - {rate: 1.0e-5}
  stop:
    volumetric_strain: 0.3 # true volumetric strain, 3 x the per-edge strain
  thermo_every: 1000

checkpoint:
  every_seconds: 300
  keep: 2
