#pragma once
// Shared pieces of the renderer tests: one GL context per test process, analytic test scenes
// written into the test's scratch folder.
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "simulator/render/gl_context.h"
#include "simulator/render/obj_writer.h"
#include "simulator/render/scene.h"
#include "tests/test_util.h"

namespace esvio::render::test {

inline std::shared_ptr<GlContext> context() {
  static std::shared_ptr<GlContext> ctx = std::make_shared<GlContext>();
  return ctx;
}

/// n x n checkerboard of squares of `square` px, black top-left square.
inline cv::Mat checkerImage(int n, int square) {
  cv::Mat img(n * square, n * square, CV_8UC1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<unsigned char>(y, x) = ((x / square + y / square) % 2) ? 255 : 0;
  return img;
}

/// A 1 x 1 m plane in the model's z = 0 plane, x, y in [0, 1], carrying an 8 x 8 checkerboard:
/// the inner corners sit at (i/8, j/8, 0), i, j = 1..7.
inline std::filesystem::path writeCheckerPlane(const std::filesystem::path& dir) {
  cv::imwrite((dir / "checker.png").string(), checkerImage(8, 128));
  ObjWriter w;
  w.material("checker", "checker.png");
  w.quad("checker", {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0});
  w.write(dir.string(), "checker_plane");
  return dir / "checker_plane.obj";
}

/// A plain quad (no texture), Kd = kd, corners given.
inline std::filesystem::path writeQuad(const std::filesystem::path& dir, const std::string& stem,
                                       const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                       const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                                       double kd = 1.0) {
  ObjWriter w;
  w.material("plain", "", Eigen::Vector3d::Constant(kd));
  w.quad("plain", p0, p1, p2, p3);
  w.write(dir.string(), stem);
  return dir / (stem + ".obj");
}

/// Unlit scene: intensity = albedo exactly.
inline Scene unlitScene() {
  Scene s;
  s.lighting.ambient = 1.0;
  s.lighting.directional = 0.0;
  return s;
}

inline core::CameraModel davis240() {
  return core::CameraModel(240, 180, core::Vec4(196.639, 196.733, 105.064, 72.4717),
                           core::DistortionModel::kRadTan,
                           core::Vec4(-0.336733, 0.111789, -0.00140053, -0.000459594));
}

inline core::CameraModel pinhole(int w, int h, double f, double cx, double cy) {
  return core::CameraModel(w, h, core::Vec4(f, f, cx, cy), core::DistortionModel::kRadTan,
                           core::Vec4::Zero());
}

}  // namespace esvio::render::test
