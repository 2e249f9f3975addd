# expect: 14:36 protocol.schedule[2].until_strain
# until_strain 0.02 ends inside the strain the for_strain segment before it lasts (0.01 + 0.02)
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
    - {rate: 1.0e-4, for_strain: 0.02}
    - {rate: 1.0e-3, until_strain: 0.02}
    - {rate: 1.0e-2}
  stop:
    phi: 0.9
