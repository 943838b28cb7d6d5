#include "simulator/render/clutter_scene.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace esvio::render {

std::string ClutterOptions::validate() const {
  if (objects < 0 || objects > 100000) return "objects: must be in [0, 100000]";
  if (rings < 2 || rings > 256) return "rings: must be in [2, 256]";
  if (!(half_size > 0.5) || !(height > 0.5)) return "half_size, height: must be > 0.5 m";
  if (!(min_radius > 0.0) || !(max_radius >= min_radius) || !(2 * max_radius < height))
    return "min_radius, max_radius: need 0 < min <= max < height / 2";
  return "";
}

namespace {

// UV sphere of unit radius at the origin with one colour: rings x 2 rings quads.
MeshPart sphere(int rings, const Eigen::Vector3f& colour) {
  MeshPart p;
  const int seg = 2 * rings;
  for (int i = 0; i <= rings; ++i) {
    const double th = M_PI * i / rings;
    for (int j = 0; j <= seg; ++j) {
      const double ph = 2.0 * M_PI * j / seg;
      const Eigen::Vector3f n(static_cast<float>(std::sin(th) * std::cos(ph)),
                              static_cast<float>(std::sin(th) * std::sin(ph)),
                              static_cast<float>(std::cos(th)));
      p.positions.push_back(n);
      p.normals.push_back(n);
      p.colours.push_back(colour);
    }
  }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < seg; ++j) {
      const uint32_t a = static_cast<uint32_t>(i * (seg + 1) + j), b = a + 1,
                     c = a + static_cast<uint32_t>(seg + 1), d = c + 1;
      p.indices.insert(p.indices.end(), {a, c, b, b, c, d});
    }
  return p;
}

// The room: an axis-aligned box with inward normals, each face its own grey.
MeshPart room(double h, double z) {
  MeshPart p;
  const float H = static_cast<float>(h), Z = static_cast<float>(z);
  const Eigen::Vector3f c[8] = {{-H, -H, 0}, {H, -H, 0}, {H, H, 0}, {-H, H, 0},
                                {-H, -H, Z}, {H, -H, Z}, {H, H, Z}, {-H, H, Z}};
  // Faces as corner quadruples, each listed so that (b - a) x (c - a) points into the room.
  const int f[6][4] = {{0, 1, 2, 3}, {4, 7, 6, 5}, {0, 4, 5, 1},
                       {1, 5, 6, 2}, {2, 6, 7, 3}, {3, 7, 4, 0}};
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3f n = (c[f[k][1]] - c[f[k][0]]).cross(c[f[k][2]] - c[f[k][0]]).normalized();
    const uint32_t base = static_cast<uint32_t>(p.positions.size());
    for (int v = 0; v < 4; ++v) {
      p.positions.push_back(c[f[k][v]]);
      p.normals.push_back(n);
      p.colours.push_back(Eigen::Vector3f::Constant(0.3f + 0.1f * static_cast<float>(k)));
    }
    p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  return p;
}

}  // namespace

Scene makeClutterScene(const ClutterOptions& opt) {
  if (const std::string e = opt.validate(); !e.empty())
    throw std::invalid_argument("ClutterOptions." + e);
  Scene s;
  s.name = "clutter";
  SceneObject walls;
  walls.model.file = "clutter:room";
  walls.model.materials.emplace_back();
  walls.model.parts.push_back(room(opt.half_size, opt.height));
  s.objects.push_back(std::move(walls));
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int i = 0; i < opt.objects; ++i) {
    // Draws in named steps: argument evaluation order is unspecified.
    const double r = opt.min_radius + (opt.max_radius - opt.min_radius) * U(rng);
    const double x = (2.0 * U(rng) - 1.0) * (opt.half_size - r);
    const double y = (2.0 * U(rng) - 1.0) * (opt.half_size - r);
    const double z = r + (opt.height - 2.0 * r) * U(rng);
    const float red = static_cast<float>(0.2 + 0.8 * U(rng));
    const float green = static_cast<float>(0.2 + 0.8 * U(rng));
    const float blue = static_cast<float>(0.2 + 0.8 * U(rng));
    SceneObject o;
    o.model.file = "clutter:sphere" + std::to_string(i);
    o.model.materials.emplace_back();
    o.model.parts.push_back(sphere(opt.rings, Eigen::Vector3f(red, green, blue)));
    o.T_MtoW = core::Pose(core::Quat::Identity(), core::Vec3(x, y, z));
    o.scale = Eigen::Vector3d::Constant(r);
    s.objects.push_back(std::move(o));
  }
  const core::Vec3 eye(0.0, 0.0, 0.5 * opt.height);
  const std::pair<const char*, core::Vec3> dirs[4] = {
      {"x+", {1, 0, 0}}, {"y+", {0, 1, 0}}, {"x-", {-1, 0, 0}}, {"y-", {0, -1, 0}}};
  for (const auto& [name, d] : dirs) s.views.push_back({name, lookAt(eye, eye + d)});
  return s;
}

}  // namespace esvio::render
