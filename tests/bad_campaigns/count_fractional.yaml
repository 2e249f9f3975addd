# expect: 6:12 scene.grains.count
# a fractional count
name: bad
scene:
  grains:
    count: 8.5
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
