# expect: 15:21 share_trajectories
# yes is not a boolean here (true/false only)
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
share_trajectories: yes
