#include "simulator/render/obj_writer.h"

#include <array>
#include <fstream>
#include <iomanip>
#include <stdexcept>

namespace esvio::render {

void ObjWriter::material(const std::string& name, const std::string& texture,
                         const Eigen::Vector3d& kd) {
  materials_.push_back({name, texture, kd});
}

void ObjWriter::quad(const std::string& material, const Eigen::Vector3d& p0,
                     const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                     const Eigen::Vector3d& p3, double u_repeat, double v_repeat) {
  Face f;
  f.material = material;
  const std::array<Eigen::Vector3d, 4> p = {p0, p1, p2, p3};
  const std::array<Eigen::Vector2d, 4> t = {Eigen::Vector2d(0, 0), Eigen::Vector2d(u_repeat, 0),
                                            Eigen::Vector2d(u_repeat, v_repeat),
                                            Eigen::Vector2d(0, v_repeat)};
  for (int i = 0; i < 4; ++i) {
    v_.push_back(p[static_cast<size_t>(i)]);
    t_.push_back(t[static_cast<size_t>(i)]);
    f.v[i] = static_cast<int>(v_.size());  // OBJ indices are 1-based
    f.t[i] = static_cast<int>(t_.size());
  }
  n_.push_back((p1 - p0).cross(p3 - p0).normalized());
  f.n = static_cast<int>(n_.size());
  faces_.push_back(f);
}

void ObjWriter::box(const std::string& material, const Eigen::Vector3d& c,
                    const Eigen::Vector3d& size, double tile_m, bool inward, bool skip_bottom) {
  const Eigen::Vector3d h = size / 2.0;
  // Corner (sx, sy, sz) in {-1, 1}^3.
  auto P = [&](int sx, int sy, int sz) { return Eigen::Vector3d(c.x() + sx * h.x(), c.y() + sy * h.y(), c.z() + sz * h.z()); };
  struct F {
    std::array<Eigen::Vector3d, 4> p;
    double w, hgt;
    bool bottom;
  };
  // Outward faces, counter-clockwise from outside, first edge horizontal (p0 bottom-left).
  const std::array<F, 6> faces = {{
      {{P(1, -1, -1), P(1, 1, -1), P(1, 1, 1), P(1, -1, 1)}, size.y(), size.z(), false},      // +x
      {{P(-1, 1, -1), P(-1, -1, -1), P(-1, -1, 1), P(-1, 1, 1)}, size.y(), size.z(), false},  // -x
      {{P(1, 1, -1), P(-1, 1, -1), P(-1, 1, 1), P(1, 1, 1)}, size.x(), size.z(), false},      // +y
      {{P(-1, -1, -1), P(1, -1, -1), P(1, -1, 1), P(-1, -1, 1)}, size.x(), size.z(), false},  // -y
      {{P(-1, -1, 1), P(1, -1, 1), P(1, 1, 1), P(-1, 1, 1)}, size.x(), size.y(), false},      // +z
      {{P(-1, 1, -1), P(1, 1, -1), P(1, -1, -1), P(-1, -1, -1)}, size.x(), size.y(), true},   // -z
  }};
  for (const F& f : faces) {
    if (skip_bottom && f.bottom) continue;
    const double u = f.w / tile_m, v = f.hgt / tile_m;
    if (inward)  // reverse the order (mirror u) so that the face points inside
      quad(material, f.p[1], f.p[0], f.p[3], f.p[2], u, v);
    else
      quad(material, f.p[0], f.p[1], f.p[2], f.p[3], u, v);
  }
}

void ObjWriter::write(const std::string& dir, const std::string& stem) const {
  const std::string obj_path = dir + "/" + stem + ".obj", mtl_path = dir + "/" + stem + ".mtl";
  std::ofstream mtl(mtl_path);
  if (!mtl) throw std::runtime_error("ObjWriter: cannot write " + mtl_path);
  mtl << "# written by esvio ObjWriter\n";
  for (const Mat& m : materials_) {
    mtl << "newmtl " << m.name << "\nKd " << m.kd.x() << " " << m.kd.y() << " " << m.kd.z() << "\n";
    if (!m.texture.empty()) mtl << "map_Kd " << m.texture << "\n";
    mtl << "\n";
  }
  std::ofstream obj(obj_path);
  if (!obj) throw std::runtime_error("ObjWriter: cannot write " + obj_path);
  obj << "# written by esvio ObjWriter\nmtllib " << stem << ".mtl\n" << std::setprecision(9);
  for (const auto& v : v_) obj << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : t_) obj << "vt " << t.x() << " " << t.y() << "\n";
  for (const auto& n : n_) obj << "vn " << n.x() << " " << n.y() << " " << n.z() << "\n";
  std::string current;
  for (const Face& f : faces_) {
    if (f.material != current) {
      obj << "usemtl " << f.material << "\n";
      current = f.material;
    }
    obj << "f";
    for (int i = 0; i < 4; ++i) obj << " " << f.v[i] << "/" << f.t[i] << "/" << f.n;
    obj << "\n";
  }
  if (!obj) throw std::runtime_error("ObjWriter: write failed for " + obj_path);
}

}  // namespace esvio::render
