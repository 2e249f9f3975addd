# expect: 11:72 protocol.schedule[0].adaptive.rate_max
# an adaptive rate whose bounds are reversed
name: bad
scene:
  bulk:
    side: 6.0
sweep:
  eps_p: [1.0]
protocol:
  schedule:
    - {adaptive: {inertial_number: 1.0e-4, rate_min: 1.0e-5, rate_max: 1.0e-6}}
  stop:
    volumetric_strain: 0.09
