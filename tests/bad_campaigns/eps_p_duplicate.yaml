# expect: 9:21 sweep.eps_p[2]
# the same eps_p twice (0.1 and 1e-1)
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [0.1, 1.0, 1e-1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
