# expect: 13:34 protocol.schedule[1].for_strain
# a segment that lasts no strain
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-5, until_phi: 0.6}
    - {rate: 1.0e-9, for_strain: 0}
    - {rate: 1.0e-6}
  stop:
    phi: 0.9
