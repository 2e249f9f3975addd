# expect: 16:18 measure.targets[1]
# phi target must be in (0, 1)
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
  targets: [0.7, 1.2]
