# A 2 m x 2 m domain with four obstacles of different shapes: a rectangle, a disc, a triangle
# and a diamond, like the paper's Figure 4 four-obstacle case.
name: square-4
width: 2.0
height: 2.0
obstacles:
  - rectangle: [0.3, 0.3, 0.7, 0.6]
  - circle: {center: [1.5, 0.5], radius: 0.2}
  - polygon: [[0.35, 1.2], [0.8, 1.25], [0.5, 1.7]]
  - polygon: [[1.45, 1.1], [1.75, 1.45], [1.45, 1.8], [1.15, 1.45]]
