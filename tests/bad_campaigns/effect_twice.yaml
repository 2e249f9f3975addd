# expect: 8:28 effects[2]
# the same effect twice
name: bad
scene:
  grains:
    count: 8
    radius: 3
effects: [bonds, contacts, bonds]
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
