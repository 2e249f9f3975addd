# expect: 8:5 scene.grains.radiu
# unknown key two levels down (misspelt radius)
name: bad
scene:
  grains:
    count: 8
    radius: 3
    radiu: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
