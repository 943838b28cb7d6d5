# Lounge: a 7 x 6 x 2.8 m room (x in [-3.5, 3.5], y in [-3, 3], z up) furnished with
# third-party models with photographic textures (bookcases of real book spines, a stone
# fireplace, a pool table, a couch, rugs, crates, plants), from Debian's
# sweethome3d-furniture (BlendSwap CC0, Kator Legaz CC-BY 3.0 US, Scopia CC-BY 3.0; see
# scenes/README.md). Made by tools/thirdparty_scene/make_lounge.py --write-scene; the
# models are extracted to scenes/thirdparty/ by the same script (without the flag).
name: lounge
background: 0.0
lighting:
  ambient: 0.45
  directional: 0.55
  direction_inW: [0.3, -0.4, -1.0]
meshes:
  - file: meshes/lounge_room.obj
  - file: thirdparty/katorlegaz/full-bookcase/full-bookcase.obj
    T_MtoW: {p: [-2.6, 2.865326, 0.939311], q_wxyz: [0.707107, 0.707107, 0, 0]}
    scale: [0.011214, 0.011208, 0.011193]
  - file: thirdparty/katorlegaz/full-bookcase/full-bookcase.obj
    T_MtoW: {p: [-1.7, 2.865326, 0.939311], q_wxyz: [0.707107, 0.707107, 0, 0]}
    scale: [0.011214, 0.011208, 0.011193]
  - file: thirdparty/scopia/fireplace2/fireplace2.obj
    T_MtoW: {p: [0.002163, 2.730464, 0.452513], q_wxyz: [0.707107, 0.707107, 0, 0]}
    scale: [0.009997, 0.01, 0.009993]
  - file: thirdparty/katorlegaz/full-bookcase/full-bookcase.obj
    T_MtoW: {p: [1.7, 2.865326, 0.939311], q_wxyz: [0.707107, 0.707107, 0, 0]}
    scale: [0.011214, 0.011208, 0.011193]
  - file: thirdparty/scopia/wood_logs/wood_logs.obj
    T_MtoW: {p: [0.840229, 2.50728, 0.093695], q_wxyz: [0.707107, 0.707107, 0, 0]}
    scale: [0.010011, 0.009995, 0.010001]
  - file: thirdparty/blendswap-cc-0/televisionCabinet/televisionCabinet.obj
    T_MtoW: {p: [-3.16775, 0.19924, 0.083119], q_wxyz: [0.5, 0.5, 0.5, 0.5]}
    scale: [0.010002, 0.009999, 0.010003]
  - file: thirdparty/scopia/ficus/ficus.obj
    T_MtoW: {p: [-3.145878, -1.387789, 0], q_wxyz: [0.5, 0.5, 0.5, 0.5]}
    scale: [0.010009, 0.010001, 0.009995]
  - file: thirdparty/scopia/dart_game/dart_game.obj
    T_MtoW: {p: [-3.481474, -2.2, 1.5265], q_wxyz: [0.5, 0.5, 0.5, 0.5]}
    scale: [0.01, 0.01, 0.010026]
  - file: thirdparty/katorlegaz/oriental-rug/oriental-rug.obj
    T_MtoW: {p: [-1.200293, 0.199899, 0.00784], q_wxyz: [0.5, 0.5, 0.5, 0.5]}
    scale: [0.007575, 0.007562, 0.007577]
  - file: thirdparty/blendswap-cc-0/couch2/couch2.obj
    T_MtoW: {p: [0.78377, 0.2, 0], q_wxyz: [0.5, 0.5, -0.5, -0.5]}
    scale: [0.01, 0.010001, 0.009998]
  - file: thirdparty/scopia/coffee-table2/coffee-table2.obj
    T_MtoW: {p: [-1.200466, -0.566043, 0.446932], q_wxyz: [0.5, 0.5, 0.5, 0.5]}
    scale: [0.009997, 0.010008, 0.010008]
  - file: thirdparty/scopia/bonsai-tree/bonsai-tree.obj
    T_MtoW: {p: [-1.221997, 0.161301, 0.709084], q_wxyz: [0.707107, 0.707107, 0, 0]}
    scale: [0.010007, 0.009991, 0.009987]
  - file: thirdparty/blendswap-cc-0/poolTable/poolTable.obj
    T_MtoW: {p: [2, -0.6, 0], q_wxyz: [0.5, 0.5, 0.5, 0.5]}
    scale: [0.010002, 0.009993, 0.009996]
  - file: thirdparty/blendswap-cc-0/barrel/barrel.obj
    T_MtoW: {p: [3, 2.45, -0.004198], q_wxyz: [0.696364, 0.696364, 0.122788, 0.122788]}
    scale: [0.010001, 0.010002, 0.010001]
  - file: thirdparty/blendswap-cc-0/crate/crate.obj
    T_MtoW: {p: [3.050071, 1.499874, -0.006145], q_wxyz: [0.541675, 0.541675, -0.454519, -0.454519]}
    scale: [0.009999, 0.010002, 0.009999]
  - file: thirdparty/blendswap-cc-0/crate/crate.obj
    T_MtoW: {p: [3.000118, 1.449916, 0.587855], q_wxyz: [0.627211, 0.627211, -0.326506, -0.326506]}
    scale: [0.009999, 0.010002, 0.009999]
  - file: thirdparty/blendswap-cc-0/drawersCabinet/drawersCabinet.obj
    T_MtoW: {p: [3.172817, -2.29722, 0], q_wxyz: [0.5, 0.5, -0.5, -0.5]}
    scale: [0.01, 0.010002, 0.009992]
  - file: thirdparty/scopia/aquarium/aquarium.obj
    T_MtoW: {p: [3.2, -2.3, 1.154727], q_wxyz: [0.5, 0.5, -0.5, -0.5]}
    scale: [0.009999, 0.009999, 0.010008]
  - file: thirdparty/blendswap-cc-0/oakTable/oakTable.obj
    T_MtoW: {p: [-1.6, -2.1, -0.002423], q_wxyz: [0.707107, 0.707107, 0, 0]}
    scale: [0.01, 0.009996, 0.01]
  - file: thirdparty/blendswap-cc-0/oakChair/oakChair.obj
    T_MtoW: {p: [-2.265191, -2.10008, 0.018488], q_wxyz: [0.5, 0.5, 0.5, 0.5]}
    scale: [0.010001, 0.009999, 0.009997]
  - file: thirdparty/blendswap-cc-0/oakChair/oakChair.obj
    T_MtoW: {p: [-0.934809, -2.09992, 0.018488], q_wxyz: [0.5, 0.5, -0.5, -0.5]}
    scale: [0.010001, 0.009999, 0.009997]
  - file: thirdparty/scopia/japanese_style_screen/japanese_style_screen.obj
    T_MtoW: {p: [0.581153, -2.848242, 0], q_wxyz: [0, 0, 0.707107, 0.707107]}
    scale: [0.01, 0.01, 0.01]
  - file: thirdparty/blendswap-cc-0/table_football/table_football.obj
    T_MtoW: {p: [1.410977, -2.298115, 0.400804], q_wxyz: [0, 0, 0.707107, 0.707107]}
    scale: [0.010002, 0.01, 0.009999]
  - file: thirdparty/blendswap-cc-0/fireExtinguisher/fireExtinguisher.obj
    T_MtoW: {p: [2.57312, -2.85, 0.001075], q_wxyz: [0, 0, 0.707107, 0.707107]}
    scale: [0.010007, 0.009997, 0.009991]
views:
  - {name: fireplace, p_CinW: [0.0, -1.2, 1.5], look_at_W: [0.0, 3.0, 1.2]}
  - {name: pool, p_CinW: [-0.8, 0.8, 1.6], look_at_W: [2.5, -1.0, 0.8]}
  - {name: tv, p_CinW: [1.0, 0.2, 1.4], look_at_W: [-3.5, 0.0, 1.0]}
