# expect: 13:36 protocol.schedule[1].until_strain
# until_strain must increase
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-5, until_strain: 0.01}
    - {rate: 1.0e-4, until_strain: 0.005}
    - {rate: 1.0e-3}
  stop:
    phi: 0.9
