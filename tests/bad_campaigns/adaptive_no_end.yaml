# expect: 11:7 protocol.schedule[0]
# an adaptive segment that is not the last and has no end (no until_strain, until_phi or for_strain)
name: bad
scene:
  bulk:
    side: 6.0
sweep:
  eps_p: [1.0]
protocol:
  schedule:
    - {adaptive: {inertial_number: 1.0e-4, rate_min: 1.0e-9, rate_max: 1.0e-4}}
    - {rate: 1.0e-5}
  stop:
    volumetric_strain: 0.09
