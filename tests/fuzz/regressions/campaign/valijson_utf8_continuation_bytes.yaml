# expect: 9:16 sweep.eps_p[1]
# wrong type inside a list
name: bad
scene:
  grains:
    count: 4
    radius: 3
sweep:
  eps_p: [1.0, abc]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
