# expect: 7:5 scene.grains.radius
# a key with nothing after it
name: bad
scene:
  grains:
    count: 8
    radius:
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
