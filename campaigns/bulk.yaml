# yaml-language-server: $schema=../schemas/campaign.schema.json
# The paper's appendix: compaction of the bulk solid the grains are cut from,
# a periodic cube of side 50 d (about 154,000 particles), at a constant true
# strain rate of 1e-6 / tau, to a true volumetric strain of about 0.6. The
# pressure against volumetric strain (from the time series) is the appendix's
# figure: slope K = 1.24 k/d for eps_p >= 0.5, a near plateau after yield for
# small eps_p. About 2e6 steps per job: a cluster job.
name: bulk
description: >
  Appendix: bulk solid, 50 d cube, rate 1e-6, pressure against true
  volumetric strain up to 0.6 for several eps_p.

scene:
  bulk:
    side: 50.0             # d
    solid:
      phi_insert: 0.65
      bond_cutoff: 1.5

effects: [bonds, plasticity, contacts, contact_cubic, damping]

sweep:
  eps_p: [1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01]

protocol:
  dt: 0.1
  schedule:
    - {rate: 1.0e-6}       # constant; the paper found 1e-5 "virtually" the same
  stop:
    volumetric_strain: 0.6 # true volumetric strain, 3 x the per-edge strain
  thermo_every: 5000

# No phi targets: the appendix's curve is the time series itself. A bond
# strain histogram at a few states could be added with measure.targets.

checkpoint:
  every_seconds: 1800
  keep: 3
