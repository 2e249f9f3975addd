# expect: 9:26 sweep.eps_p.to
# range with to below from
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: {from: 1.0, to: 0.01, count: 5}
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
