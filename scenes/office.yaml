# Indoor office, 6 x 5 x 3 m (x in [-3, 3], y in [-2.5, 2.5], z in [0, 3], z up), like the
# handheld sequences of VECtor / rpg: textured walls, floor and ceiling, posters, a door, a desk,
# cabinets, a bookshelf, a pillar and crates. Meshes and textures: tools/esvio_make_textures.
name: office
background: 0.0
lighting:
  ambient: 0.45
  directional: 0.55
  direction_inW: [0.3, -0.4, -1.0]
meshes:
  - file: meshes/office_room.obj
  - file: meshes/office_furniture.obj
  - file: meshes/crate.obj
    T_MtoW: {p: [1.9, 0.9, 0.0], rpy_deg: [0, 0, 20]}
    scale: 0.5
  - file: meshes/crate.obj
    T_MtoW: {p: [2.0, 0.3, 0.0], rpy_deg: [0, 0, -10]}
    scale: [0.6, 0.4, 0.35]
    texture: textures/wall_checker.png
  - file: meshes/crate.obj
    T_MtoW: {p: [-1.3, 1.6, 0.0], rpy_deg: [0, 0, 45]}
    scale: [0.4, 0.4, 0.7]
views:
  - {name: door, p_CinW: [2.3, -1.8, 1.5], look_at_W: [-2.0, 1.0, 1.0]}
  - {name: desk, p_CinW: [-1.6, -1.2, 1.6], look_at_W: [1.0, 2.0, 0.8]}
  - {name: posters, p_CinW: [-1.0, 0.5, 1.4], look_at_W: [3.0, -0.3, 1.5]}
