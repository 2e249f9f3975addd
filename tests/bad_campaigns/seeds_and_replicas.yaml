# expect: 11:13 sweep.replicas
# seeds and replicas both given
name: bad
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0]
  seeds: [1, 2]
  replicas: 2
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
