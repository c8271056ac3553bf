# The paper's simulation study (Sec. V-A, Figs. 4-7): the 2 m domains and the arena, 50 robots for 160 s, 10 seeds.
name: paper
description: >-
  The paper's simulation study (Sec. V-A, Figs. 4-7): 50 point robots (sensing radius 0.06 m,
  v = 0.2 m/s, p_th = 0.2) explore each domain for 160 s; the map is built at the domain's
  default resolution (0.01 m) and compared with the true map, over 10 seeds. The paper reports
  the correct number of obstacles and a collision-free AGVD for every domain.
domains: [square-1, square-3, square-4, arena]
robots: 50
durations: 160
speed: 0.2
seeds: 10
simulation:
  p_turn: 0.2
  sensing_radius: 0.06
evaluation:
  pairs: 100
  seed: 0
