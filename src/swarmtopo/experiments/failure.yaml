# The paper's failure case (Sec. V-A, Fig. 8): the 20 m x 20 m domain explored by 300 robots for 200 s.
name: failure
description: >-
  The paper's failure case (Sec. V-A, Fig. 8): 300 robots explore the 20 m x 20 m `large`
  domain for 200 s. The paper reports that the map misses the 0.6 m gap between the two central
  rectangles (few robots pass through it while their estimates are still good) and takes
  unexplored free regions for obstacles, while the AGVD stays collision-free. Look at
  *gap crossed* (does the AGVD run through the narrowest passage, the 0.6 m gap?), at
  *free → obstacle* (fraction of the true free area taken for obstacle) and at *safe paths*.
domains: [large]
robots: 300
durations: 200
speed: 0.2
seeds: 3
evaluation:
  pairs: 100
  seed: 0
outputs:
  maps: true
  figures: true
