# expect: 9:16 sweep.eps_p[1]
# out of range: eps_p in (0, 10]
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 20]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
