# expect: 11:32 protocol.schedule[0].adaptive
# a segment with both a fixed and an adaptive rate
name: bad
scene:
  bulk:
    side: 6.0
sweep:
  eps_p: [1.0]
protocol:
  schedule:
    - {rate: 1.0e-5, adaptive: {inertial_number: 1.0e-4, rate_min: 1.0e-9, rate_max: 1.0e-4}}
  stop:
    volumetric_strain: 0.09
