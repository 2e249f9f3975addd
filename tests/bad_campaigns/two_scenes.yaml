# expect: 5:3 scene
# a scene that is grains and bulk at once
name: bad
scene:
  grains:
    count: 8
    radius: 3
  bulk:
    side: 10
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
