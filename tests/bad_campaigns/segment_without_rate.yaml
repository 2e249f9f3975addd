# expect: 11:7 protocol.schedule[0]
# a segment with neither a rate nor an adaptive rate
name: bad
scene:
  bulk:
    side: 6.0
sweep:
  eps_p: [1.0]
protocol:
  schedule:
    - {until_strain: 0.01}
    - {rate: 1.0e-5}
  stop:
    volumetric_strain: 0.09
