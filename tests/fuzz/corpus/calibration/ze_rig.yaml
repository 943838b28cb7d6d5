label: "two-camera rig"
cameras:
- camera:
    image_height: 180
    image_width: 240
    type: pinhole
    intrinsics:
      cols: 1
      rows: 4
      data: [200.0, 200.0, 120.0, 90.0]
    distortion:
      type: radial-tangential
      parameters:
        cols: 1
        rows: 4
        data: [-0.3, 0.1, 0.001, -0.0005]
  T_B_C:
    cols: 4
    rows: 4
    data: [1.0, 0.0, 0.0, 0.01,
           0.0, 1.0, 0.0, 0.0,
           0.0, 0.0, 1.0, 0.03,
           0.0, 0.0, 0.0, 1.0]
- camera:
    image_height: 180
    image_width: 240
    type: pinhole
    intrinsics:
      cols: 1
      rows: 4
      data: [201.0, 201.0, 121.0, 91.0]
    distortion:
      type: equidistant
      parameters:
        cols: 1
        rows: 4
        data: [0.1, -0.01, 0.001, 0.0]
  T_B_C:
    cols: 4
    rows: 4
    data: [1.0, 0.0, 0.0, -0.14,
           0.0, 1.0, 0.0, 0.0,
           0.0, 0.0, 1.0, 0.03,
           0.0, 0.0, 0.0, 1.0]
