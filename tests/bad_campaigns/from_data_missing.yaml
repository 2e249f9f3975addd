# expect: 6:11 scene.from_data.path
# a data file that does not exist
name: bad
scene:
  from_data:
    path: no-such-file.data
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
