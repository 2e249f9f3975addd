# expect: 13:34 protocol.schedule[1].for_strain
# contradictory: the for_strain segment ends at per-edge strain 0.1 + 0.15, beyond the stop's 0.6 / 3
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-5, until_strain: 0.1}
    - {rate: 1.0e-4, for_strain: 0.15}
    - {rate: 1.0e-3}
  stop:
    volumetric_strain: 0.6
