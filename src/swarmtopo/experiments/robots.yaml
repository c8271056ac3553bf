# How many robots and how long: a sweep of the swarm size and the duration on the three-obstacle square.
name: robots
description: >-
  How the success of the method depends on the swarm: the number of robots N and the
  exploration time T are swept on the three-obstacle 2 m square (other parameters as in the
  paper, 5 seeds). The figure plots the success rate of N_O against N for each T.
domains: [square-3]
robots: [5, 10, 25, 50, 100]
durations: [40, 80, 160]
speed: 0.2
seeds: 5
evaluation:
  pairs: 50
  seed: 0
outputs:
  maps: false
