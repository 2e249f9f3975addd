# expect: 11:92 protocol.schedule[0].adaptive.max_factor
# an adaptive rate that may never change (max_factor 1)
name: bad
scene:
  bulk:
    side: 6.0
sweep:
  eps_p: [1.0]
protocol:
  schedule:
    - {adaptive: {inertial_number: 1.0e-4, rate_min: 1.0e-9, rate_max: 1.0e-4, max_factor: 1}}
  stop:
    volumetric_strain: 0.09
