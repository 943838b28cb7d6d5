lighting: {ambient: .nan, direction_inW: [0, 0, 0]}
meshes:
  - {file: m.obj, T_MtoW: {p: [1, 2], q_wxyz: [0, 0, 0, 0]}, scale: -1}
views:
  - {name: up, p_CinW: [0, 0, 0], look_at_W: [0, 0, 5]}
