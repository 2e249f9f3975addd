# expect: 9:10 sweep.eps_p
# empty sweep
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: []
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
