# The regime sweep (issue 9): a random domain and a random swarm regime per seed, on held-out seeds 13000-13199.
name: regimes
description: >-
  How far the map can be trusted away from the paper's settings. Every seed gets a random domain
  (width and height 1.5-4 m; 1-8 obstacles of 0.2-0.6 m: rectangles, some attached to a wall,
  discs, convex and concave L-shaped polygons; every passage at least 0.15 m wide) and one
  regime drawn uniformly from the swarm sizes, durations and speeds below (combinations of more
  than 48,000 robot-seconds are left out to bound the run time: 100 robots run up to 400 s, 300
  robots up to 160 s). The swarm size is not scaled with the area, so the coverage (robot-metres
  per m^2 of free area) spans from far below to far above the paper's 400. Each run is
  simulated, built with the default build and evaluated against the true map. Development uses
  seeds 0-99 (--seeds 0:100). The verdict is asked to resolve the generator's smallest obstacles
  (smallest_obstacle 0.2 m). The README reports held-out seeds 13000-13199, run once with version
  0.10's code (version 0.9's count, verdict and roadmap, with best-estimate shapes), then seeds
  14000-14199 and 15000-15199 with the same build and the planner-exposure column, seeds
  12000-12199, run once with version 0.9's code, and seeds 11000-11199, run once with version
  0.8's code (the same model: version 0.9 computes the cell integrals faster, to the same
  values). Seeds 10000-10199 were held out for version 0.8 before the path-segment kernel (run
  once by default and once with thinnest_obstacle 0.1, the opt-in thin-obstacle model); seeds
  9000-9199 were held out for version 0.7 and were development seeds of versions 0.8 to 0.10
  after that;
  seeds 8000-8199 were held out for version 0.6 and seeds 8000-8099 were development seeds of
  version 0.7 after that; 7000-7199 were held out for version 0.5 (run at three roadmap
  risks) and were development seeds of version 0.6 after that; 6000-6199 (before the candidate holes were
  blocked), 5000-5199 (verdict resolving 0.3 m) and 4000-4199 (before the blur condition) were
  run once with earlier states of it. Seeds 1000-1199, 2000-2199 and 3000-3199 were held out
  for earlier versions and have been looked at since.
random_domains:
  width: [1.5, 4.0]
  n_obstacles: [1, 8]
  min_passage: 0.15
  size: [0.2, 0.6]
  attached: 0.2
robots: [4, 10, 25, 50, 100, 300]
durations: [80, 160, 400, 800, 1600]
speed: [0.1, 0.2]
regime: per-seed
max_robot_seconds: 48000
build:
  smallest_obstacle: 0.2  # the generator's smallest obstacle size (size[0]): the verdict must see it
seeds: "13000:13200"
evaluation:
  pairs: 50
  seed: 0
outputs:
  maps: false
