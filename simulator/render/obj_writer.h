#pragma once
// Writes simple Wavefront OBJ + MTL files (quads and boxes with metric texture tiling): the
// geometry of the bundled scenes and of test fixtures.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace esvio::render {

class ObjWriter {
 public:
  /// Declares a material; texture (may be empty) is written verbatim as map_Kd.
  void material(const std::string& name, const std::string& texture,
                const Eigen::Vector3d& kd = Eigen::Vector3d::Ones());

  /// Quad p0 p1 p2 p3, counter-clockwise seen from its front (normal (p1-p0) x (p3-p0)).
  /// Texture coordinates (0,0) at p0, (u_repeat, 0) at p1, (u_repeat, v_repeat) at p2; OBJ's v
  /// points up the image, so p0 is the bottom-left corner of the picture.
  void quad(const std::string& material, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
            const Eigen::Vector3d& p2, const Eigen::Vector3d& p3, double u_repeat = 1.0,
            double v_repeat = 1.0);

  /// Axis-aligned box [centre +- size/2]; one texture repeat spans tile_m metres on every face.
  /// inward = faces point inside (rooms, sky boxes). skip_bottom omits the -z face.
  void box(const std::string& material, const Eigen::Vector3d& centre,
           const Eigen::Vector3d& size, double tile_m, bool inward = false,
           bool skip_bottom = false);

  /// Writes <dir>/<stem>.obj and <dir>/<stem>.mtl. Throws std::runtime_error on I/O failure.
  void write(const std::string& dir, const std::string& stem) const;

  size_t quadCount() const { return faces_.size(); }

 private:
  struct Face {
    std::string material;
    int v[4], t[4], n;
  };
  struct Mat {
    std::string name, texture;
    Eigen::Vector3d kd;
  };
  std::vector<Eigen::Vector3d> v_, n_;
  std::vector<Eigen::Vector2d> t_;
  std::vector<Face> faces_;
  std::vector<Mat> materials_;
};

}  // namespace esvio::render
