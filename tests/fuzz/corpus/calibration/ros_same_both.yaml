image_width: 240
image_height: 180
camera_name: left
camera_matrix:
  rows: 3
  cols: 3
  data: [200.0, 0, 120.0, 0, 200.0, 90.0, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 4
  data: [-0.3, 0.1, -0.001, -0.0005]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [160, 0, 110, 0, 0, 160, 80, 0, 0, 0, 1, 0]
T_right_left:
  rows: 3
  cols: 4
  data: [1, 0, 0, -0.15, 0, 1, 0, 0, 0, 0, 1, 0]
T_b_c:
  rows: 3
  cols: 4
  data: [0, 0, 1, 0, -1, 0, 0, 0.08, 0, -1, 0, 0]
