# The paper's robot experiment (Sec. V-B, Fig. 9): four Pheeno robots at 0.1 m/s in the 1.5 m x 2.1 m arena.
name: pheeno
description: >-
  The paper's experiment with four Pheeno robots (Sec. V-B, Fig. 9) in simulation: 4 robots at
  0.1 m/s in the 1.5 m x 2.1 m arena with two obstacles, over a sweep of the exploration time
  (5 seeds). The table below gives the shortest duration that gives the correct map (the
  right number of obstacles and an AGVD whose loops enclose them one to one) for every seed.
domains: [arena]
robots: 4
durations: [100, 200, 300, 400, 600, 800, 1200, 1600]
speed: 0.1
seeds: 5
success_threshold: 1.0
evaluation:
  pairs: 50
  seed: 0
outputs:
  maps: false
