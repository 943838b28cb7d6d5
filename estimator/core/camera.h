#pragma once
// Pinhole camera with lens distortion, as Kalibr and OpenVINS define it.
//   normalised undistorted point  xn = (X/Z, Y/Z)
//   distorted normalised point    xd = d(xn; D)
//   pixel                         uv = (fx xd_x + cx, fy xd_y + cy)
// Distortion models:
//   kRadTan      (Kalibr "radtan", ROS "plumb_bob"): D = (k1, k2, p1, p2)
//   kEquidistant (Kalibr "equidistant", OpenCV fisheye): D = (k1, k2, k3, k4)
// The Jacobians are of the pixel with respect to the input, the intrinsics F = (fx, fy, cx, cy) and
// D, in that order of parameters; they are what the MSCKF's online calibration (paper eqs. 6-7)
// needs.
#include <Eigen/Core>
#include <memory>
#include <string>

namespace esvio::core {

using Vec2 = Eigen::Vector2d;
using Vec4 = Eigen::Vector4d;
using Mat22 = Eigen::Matrix2d;
using Mat23 = Eigen::Matrix<double, 2, 3>;
using Mat24 = Eigen::Matrix<double, 2, 4>;

enum class DistortionModel { kRadTan, kEquidistant };

/// "radtan"/"plumb_bob" -> kRadTan, "equidistant"/"fisheye"/"equi" -> kEquidistant.
/// Returns false for an unknown name.
bool parseDistortionModel(const std::string& name, DistortionModel* out);
std::string toString(DistortionModel m);

class CameraModel {
 public:
  CameraModel() = default;
  CameraModel(int width, int height, const Vec4& intrinsics, DistortionModel model,
              const Vec4& distortion);

  int width() const { return width_; }
  int height() const { return height_; }
  const Vec4& intrinsics() const { return F_; }  ///< fx, fy, cx, cy
  const Vec4& distortion() const { return D_; }
  DistortionModel model() const { return model_; }
  void setIntrinsics(const Vec4& F) { F_ = F; }
  void setDistortion(const Vec4& D) { D_ = D; }

  /// Empty when valid, else "field: reason".
  std::string validate() const;

  /// xn (normalised, undistorted) -> pixel. Optional Jacobians d(uv)/d(xn), d(uv)/dF, d(uv)/dD.
  Vec2 distort(const Vec2& xn, Mat22* H_xn = nullptr, Mat24* H_F = nullptr,
               Mat24* H_D = nullptr) const;
  /// pixel -> xn (normalised, undistorted), by Gauss-Newton on distort(). Returns false if it did
  /// not converge (point far outside the model's valid region).
  bool undistort(const Vec2& uv, Vec2* xn) const;

  /// Point in the camera frame -> pixel. False when Z <= 0. Optional d(uv)/d(p_FinC).
  bool project(const Eigen::Vector3d& p_FinC, Vec2* uv, Mat23* H_p = nullptr) const;
  /// Pixel -> ray in the camera frame with Z = 1. False if undistortion failed.
  bool unproject(const Vec2& uv, Eigen::Vector3d* ray) const;

  bool inImage(const Vec2& uv, double border = 0.0) const {
    return uv.x() >= border && uv.y() >= border && uv.x() <= width_ - 1 - border &&
           uv.y() <= height_ - 1 - border;
  }

 private:
  int width_ = 0;
  int height_ = 0;
  Vec4 F_ = Vec4::Zero();
  DistortionModel model_ = DistortionModel::kRadTan;
  Vec4 D_ = Vec4::Zero();
};

}  // namespace esvio::core
