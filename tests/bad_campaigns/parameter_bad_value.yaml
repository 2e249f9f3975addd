# expect: 11:25 sweep.parameters['protocol.dt'][1]
# a swept value out of its field's range
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0]
  parameters:
    protocol.dt: [0.05, -1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
