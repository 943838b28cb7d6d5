#pragma once
// Dynamic initialiser, internal: the stereo rig's projection geometry in the left-camera frame,
// two-view triangulation, and robust Gauss-Newton refinement of one point or one pose
// (dynamic_initializer.h, step 1). Used only by the dynamic_init_* files.
#include <vector>

#include "estimator/core/camera.h"
#include "estimator/core/pose.h"
#include "estimator/core/rig.h"
#include "estimator/msckf/dynamic_initializer.h"

namespace esvio::msckf::dyninit {

/// One observation of a known point from a frame with pose T_WtoC0 (for point refinement).
struct PointObs {
  const Pose* T_WtoC0;
  int cam;
  core::Vec2 uv;
};
/// One observation of a known point X_W (for pose refinement).
struct PoseObs {
  Vec3 X_W;
  int cam;
  core::Vec2 uv;
};

/// IRLS weight of the Huber loss at error e (threshold k) and the loss itself (e^2 inside).
double huberWeight(double e, double k);
double huberCost(double e, double k);

/// Projection geometry of the rig in the left-camera frame. Keeps a reference to `o` (huber_px,
/// min_depth, max_depth, max_stereo_px are read): `o` must outlive it.
class StereoGeometry {
 public:
  StereoGeometry(const core::RigCalibration& rig, const DynamicInitializerOptions& o);

  /// Pixel residual r = uv - pi(X) of X_C0 (point in the left camera of the observing frame) in
  /// camera `cam`, and d pi / d X_C0. False when the point is not in front of the camera.
  bool residual(const Vec3& X_C0, int cam, const core::Vec2& uv, core::Vec2* r,
                core::Mat23* H) const;

  /// Robust Gauss-Newton on X_W with every observation whose error is within `gate` px.
  /// False (X_W untouched) when the system is singular or the point ends behind a camera.
  bool refinePoint(const std::vector<PointObs>& obs, double gate, int iterations, Vec3* X_W) const;

  /// Robust Gauss-Newton on T_WtoC0 (left perturbation: X_C0 <- Exp(dth) X_C0 + dp, so that
  /// d X_C0 = [-[X_C0]x, I] [dth; dp]). Returns the number of observations within `gate`.
  int refinePose(const std::vector<PoseObs>& obs, double gate, int iterations, Pose* T) const;

  int countInliers(const std::vector<PoseObs>& obs, const Pose& T, double gate) const;

  /// Two-ray least squares lambda0 b0 - lambda1 R b1 = p_C1inC0, then Gauss-Newton on the pixel
  /// error of both cameras; checks depth and pixel error in both.
  bool triangulate(const core::Vec2& uv0, const core::Vec2& uv1, Vec3* X_C0) const;

 private:
  const DynamicInitializerOptions& opt_;
  Pose T_C0toC_[2];
  Mat3 R_C0toC_[2];
  const core::CameraModel* model_[2];
};

}  // namespace esvio::msckf::dyninit
