# expect: 11:36 protocol.schedule[0].adaptive.inertial_number
# an adaptive rate with a non-positive target inertial number
name: bad
scene:
  bulk:
    side: 6.0
sweep:
  eps_p: [1.0]
protocol:
  schedule:
    - {adaptive: {inertial_number: 0, rate_min: 1.0e-9, rate_max: 1.0e-4}}
  stop:
    volumetric_strain: 0.09
