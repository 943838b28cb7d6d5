#pragma once
// Geometry of the bundled scenes (scenes/meshes/*.obj), built from boxes and quads.
#include <cstdint>
#include <string>

namespace esvio::tools {

/// Writes every mesh of office, street and desk into dir (texture paths "../textures/<name>.png").
/// The street layout (block lengths, heights, facade choice) is drawn from seed.
void writeSceneMeshes(const std::string& dir, std::uint64_t seed);

}  // namespace esvio::tools
