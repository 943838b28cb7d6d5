# Stereo event-camera rig, Kalibr camchain layout. T_cam_imu = T_ItoC (x_C = T x_I);
# T_cn_cnm1 = T_C0toC1; t_imu = t_cam + timeshift_cam_imu [s]. imu: Kalibr imu.yaml noise
# (continuous time, SI units), gravity magnitude [m/s^2].
cam0:
  camera_model: pinhole
  intrinsics: [81.8318725, 81.86546, 75.8693725, 58.4690525]
  distortion_model: radtan
  distortion_coeffs: [-0.031982, 0.041966, -0.000507, -0.001031]
  resolution: [160, 120]
  T_cam_imu:
  - [0.0, -1.0, 0.0, 0.0825]
  - [0.0, 0.0, -1.0, 0.024999999999999994]
  - [1.0, 0.0, 0.0, -0.10308]
  - [0.0, 0.0, 0.0, 1.0]
  timeshift_cam_imu: 0.0
  cam_overlaps: [1]
cam1:
  camera_model: pinhole
  intrinsics: [81.8712425, 81.8884875, 79.2586925, 57.36589]
  distortion_model: radtan
  distortion_coeffs: [-0.0263, 0.037995, -0.000513, 0.000167]
  resolution: [160, 120]
  T_cam_imu:
  - [0.0, -1.0, 0.0, -0.0875]
  - [0.0, 0.0, -1.0, 0.025]
  - [1.0, 0.0, 0.0, -0.10308]
  - [0.0, 0.0, 0.0, 1.0]
  timeshift_cam_imu: 0.0
  cam_overlaps: [0]
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.16999999999999998]
  - [0.0, 1.0, 0.0, 6.938893903907228e-18]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
imu:
  accelerometer_noise_density: 0.002
  accelerometer_random_walk: 0.003
  gyroscope_noise_density: 0.00016968
  gyroscope_random_walk: 1.9393e-05
  update_rate: 1000.0
  gravity: 9.81
