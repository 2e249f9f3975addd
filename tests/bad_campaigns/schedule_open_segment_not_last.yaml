# expect: 12:7 protocol.schedule[0]
# a segment without an end before the last one
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-5}
    - {rate: 1.0e-4, until_strain: 0.1}
  stop:
    phi: 0.9
