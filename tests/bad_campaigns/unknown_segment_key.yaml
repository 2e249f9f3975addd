# expect: 12:22 protocol.schedule[0].untl_strain
# unknown key inside a list item
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4, untl_strain: 0.1}
  stop:
    phi: 0.9
