# expect: 9:11 sweep.eps_p[0]
# out of range: eps_p must be > 0
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
