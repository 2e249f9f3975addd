# expect: 11:13 protocol.schedule
# an empty rate schedule
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule: []
  stop:
    phi: 0.9
