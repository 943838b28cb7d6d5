name: fuzz
background: 0.1
lighting: {ambient: 0.4, directional: 0.6, direction_inW: [0.3, -0.4, -1]}
meshes:
  - file: m.obj
    T_MtoW: {p: [0, 0, 1], q_wxyz: [1, 0, 0, 0]}
    scale: [2, 1, 1]
  - file: m.obj
    T_MtoW: {p: [1, 0, 0], rpy_deg: [0, 90, 0]}
views:
  - {name: a, p_CinW: [0, -3, 1], look_at_W: [0, 0, 1]}
