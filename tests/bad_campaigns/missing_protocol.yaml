# expect: 3:1 protocol
# missing required top-level field
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
