image_width: 1280
image_height: 720
camera_name: uav_front
camera_matrix:
  rows: 3
  cols: 3
  data: [912.350000, 0.000000, 641.270000, 0.000000, 911.800000, 362.640000, 0.000000, 0.000000, 1.000000]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.280000, 0.070000, 0.000300, -0.000200, 0.000000]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.000000, 0.000000, 0.000000, 0.000000, 1.000000, 0.000000, 0.000000, 0.000000, 1.000000]
projection_matrix:
  rows: 3
  cols: 4
  data: [781.412231, 0.000000, 645.318604, 0.000000, 0.000000, 846.035583, 361.904785, 0.000000, 0.000000, 0.000000, 1.000000, 0.000000]
