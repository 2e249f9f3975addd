# expect: 8:18 effects[1]
# an effect the table does not have
name: bad
scene:
  grains:
    count: 8
    radius: 3
effects: [bonds, plastcity, contacts]
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
