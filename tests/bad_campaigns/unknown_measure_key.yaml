# expect: 18:5 measure.phi.point
# unknown key three levels down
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
measure:
  targets: [0.7]
  phi:
    point: 1000
