# Urban canyon for driving: an 8 m wide road along x (220 m), 3 m sidewalks, building blocks of
# 8-24 m on both sides (facade textures with windows, signs), parked cars, bins and poles, a
# ground plane and a sky box. World z up; the road centre line is y = 0.
name: street
background: 0.0
lighting:
  ambient: 0.5
  directional: 0.5
  direction_inW: [0.4, 0.6, -1.0]
meshes:
  - file: meshes/street.obj
  - file: meshes/crate.obj          # bins
    T_MtoW: {p: [-60.0, 6.2, 0.15], rpy_deg: [0, 0, 10]}
    scale: [0.6, 0.6, 1.0]
  - file: meshes/crate.obj
    T_MtoW: {p: [-35.0, -6.3, 0.15], rpy_deg: [0, 0, -5]}
    scale: [0.6, 0.6, 1.0]
  - file: meshes/crate.obj          # poles
    T_MtoW: {p: [-70.0, 4.6, 0.15]}
    scale: [0.15, 0.15, 5.0]
    texture: textures/wall_checker.png
  - file: meshes/crate.obj
    T_MtoW: {p: [-45.0, -4.6, 0.15]}
    scale: [0.15, 0.15, 5.0]
    texture: textures/wall_checker.png
  - file: meshes/crate.obj
    T_MtoW: {p: [-20.0, 4.6, 0.15]}
    scale: [0.15, 0.15, 5.0]
    texture: textures/wall_checker.png
  - file: meshes/crate.obj          # bus shelter
    T_MtoW: {p: [10.0, 6.0, 0.15]}
    scale: [3.0, 1.2, 2.4]
    texture: textures/poster_1.png
views:
  - {name: drive, p_CinW: [-80.0, -1.8, 1.5], look_at_W: [-60.0, -1.8, 1.4]}
  - {name: drive_right, p_CinW: [-30.0, -1.8, 1.5], look_at_W: [-20.0, -6.0, 2.0]}
  - {name: centre, p_CinW: [0.0, 1.8, 1.5], look_at_W: [20.0, 1.0, 2.0]}
