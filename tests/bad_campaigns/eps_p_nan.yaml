# expect: 9:16 sweep.eps_p[1]
# a number that is not finite
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, nan]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
