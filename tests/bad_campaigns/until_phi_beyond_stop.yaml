# expect: 12:33 protocol.schedule[0].until_phi
# contradictory: a segment that ends after compaction stops
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-5, until_phi: 0.95}
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
