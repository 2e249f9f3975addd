# expect: 16:18 measure.targets[1]
# targets out of order
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
measure:
  targets: [0.8, 0.7]
