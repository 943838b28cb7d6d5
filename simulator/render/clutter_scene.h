#pragma once
// A procedural scene of many small meshes: a closed room (a box seen from inside) cluttered with
// spheres of random size, place and colour. It stands for the furnished rooms that users build
// from many small third-party meshes (tens of thousands of triangles in hundreds of parts), the
// case the renderer's frustum culling is for: bench_render (BM_RenderClutter) and the culling
// test render it. No textures (per-vertex colours): the cost under study is per triangle and per
// part, not per texel.
#include <cstdint>
#include <string>

#include "simulator/render/scene.h"

namespace esvio::render {

struct ClutterOptions {
  int objects = 300;       ///< spheres
  int rings = 8;           ///< per sphere: rings x (2 rings) quads = 4 rings^2 triangles
  double half_size = 4.0;  ///< room: [-h, h]^2 x [0, height] [m]
  double height = 2.5;     ///< [m]
  double min_radius = 0.08, max_radius = 0.25;  ///< sphere radii [m]
  uint64_t seed = 1;
  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

/// The room and its spheres, with four views from the room's centre (names "x+", "y+", "x-",
/// "y-", looking along those axes). Deterministic in the options. Throws std::invalid_argument
/// for invalid options.
Scene makeClutterScene(const ClutterOptions& opt = {});

}  // namespace esvio::render
