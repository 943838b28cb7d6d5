#pragma once
// Voxel coordinates of the voxel map (paper Sec. "Voxel Map Management"). Space is cut into cubes
// of edge `voxel_size`; a point p lies in the voxel floor(p / voxel_size) per axis. Floor, not
// truncation toward zero: truncation would merge the cells (-1, 0) and (0, 1) into one cell of
// twice the size around every coordinate plane through the origin (Voxel-SVIO truncates).
#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace esvio::voxelmap {

using Vec3 = Eigen::Vector3d;

struct VoxelKey {
  int32_t x = 0, y = 0, z = 0;
  friend bool operator==(const VoxelKey& a, const VoxelKey& b) {
    return a.x == b.x && a.y == b.y && a.z == b.z;
  }
  friend bool operator!=(const VoxelKey& a, const VoxelKey& b) { return !(a == b); }
  VoxelKey offset(int dx, int dy, int dz) const { return {x + dx, y + dy, z + dz}; }
};

/// The voxel holding p for voxels of edge 1 / inv_size. Coordinates beyond +-2^31 voxels (6e8 m at
/// 0.3 m) are clamped; callers reject non-finite points before.
inline VoxelKey voxelKeyOf(const Vec3& p, double inv_size) {
  auto cell = [inv_size](double v) {
    const double c = std::floor(v * inv_size);
    if (c >= 2147483647.0) return INT32_MAX;
    if (c <= -2147483648.0) return INT32_MIN;
    return static_cast<int32_t>(c);
  };
  return {cell(p.x()), cell(p.y()), cell(p.z())};
}

/// Centre of a voxel of edge `size`.
inline Vec3 voxelCenter(const VoxelKey& k, double size) {
  return Vec3((k.x + 0.5) * size, (k.y + 0.5) * size, (k.z + 0.5) * size);
}

/// 64-bit hash of a key: the three coordinates packed into one word, then the splitmix64
/// finaliser (full avalanche), so that neighbouring voxels spread over the whole table. The
/// classic x*p1 ^ y*p2 ^ z*p3 (Teschner et al.) leaves low bits correlated for open addressing.
struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& k) const {
    uint64_t h = static_cast<uint64_t>(static_cast<uint32_t>(k.x));
    h = h * 0x9E3779B97F4A7C15ull + static_cast<uint32_t>(k.y);
    h = h * 0x9E3779B97F4A7C15ull + static_cast<uint32_t>(k.z);
    h ^= h >> 30;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 27;
    h *= 0x94D049BB133111EBull;
    h ^= h >> 31;
    return static_cast<std::size_t>(h);
  }
};

}  // namespace esvio::voxelmap
