# expect: 6:5 scene.grains.radius
# missing required field of the grains
name: bad
scene:
  grains:
    count: 8
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
