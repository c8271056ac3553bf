# A 2 m x 2 m domain with one obstacle (a disc), like the paper's Figure 4 single-obstacle case.
name: square-1
width: 2.0
height: 2.0
obstacles:
  - circle: {center: [1.0, 1.0], radius: 0.3}
