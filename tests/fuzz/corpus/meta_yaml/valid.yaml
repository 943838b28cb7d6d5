# How this dataset was made
scene: "scenes/office.yaml"
seed: 1
noise:
  name: "default"
  imu:
    gyroscope_noise_density: 1.6e-04
list: [1.0, 2.5]
