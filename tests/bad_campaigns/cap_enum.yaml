# expect: 9:8 model.cap
# a plastic cap that does not exist
name: bad
scene:
  grains:
    count: 8
    radius: 3
model:
  cap: r_0
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
