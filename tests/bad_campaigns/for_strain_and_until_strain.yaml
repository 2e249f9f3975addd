# expect: 12:54 protocol.schedule[0].for_strain
# a segment with two ends
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-5, until_strain: 0.01, for_strain: 0.01}
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
