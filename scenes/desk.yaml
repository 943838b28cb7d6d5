# Desk scene for small sensors (240 x 180 DAVIS): a 0.7 x 1.4 m desk at 0.75 m against the +x
# wall of a 3 x 3 x 2.5 m room, with a monitor, keyboard, books, papers, a mug and boxes.
name: desk
background: 0.0
lighting:
  ambient: 0.45
  directional: 0.55
  direction_inW: [0.5, 0.3, -1.0]
meshes:
  - file: meshes/desk.obj
  - file: meshes/crate.obj
    T_MtoW: {p: [0.95, -0.2, 0.75], rpy_deg: [0, 0, 30]}
    scale: [0.12, 0.09, 0.06]
    texture: textures/poster_3.png
views:
  - {name: user, p_CinW: [0.35, 0.0, 1.25], look_at_W: [1.1, 0.0, 0.75]}
  - {name: left, p_CinW: [0.5, -0.7, 1.1], look_at_W: [1.15, 0.1, 0.8]}
  - {name: close, p_CinW: [0.75, 0.2, 1.05], look_at_W: [1.15, -0.1, 0.75]}
