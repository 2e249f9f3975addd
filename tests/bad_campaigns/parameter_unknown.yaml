# expect: 11:5 sweep.parameters['protocol.dtt']
# a swept parameter that does not exist
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0]
  parameters:
    protocol.dtt: [0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
