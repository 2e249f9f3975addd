# expect: syntax 7 (top level)
# YAML syntax: a key indented deeper than its siblings
name: bad
scene:
  grains:
    count: 8
      radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
