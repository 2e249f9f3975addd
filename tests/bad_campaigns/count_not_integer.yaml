# expect: 6:12 scene.grains.count
# wrong type: a word for a count
name: bad
scene:
  grains:
    count: eight
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
