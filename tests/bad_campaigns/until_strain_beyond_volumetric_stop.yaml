# expect: 12:36 protocol.schedule[0].until_strain
# contradictory: a strain segment longer than the volumetric stop
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-5, until_strain: 0.3}
    - {rate: 1.0e-4}
  stop:
    volumetric_strain: 0.6
