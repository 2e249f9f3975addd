# expect: 11:7 protocol.dt
# a number beyond double range
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  dt: 1e999
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
