#include "estimator/msckf/dynamic_initializer.h"

// The orchestrator of the four steps in dynamic_initializer.h; each step is its own file:
// dynamic_init_geometry (projection, triangulation, point / pose refinement), dynamic_init_sfm
// (stereo structure from motion), dynamic_init_ba (bundle adjustment, with or without the gyro),
// dynamic_init_imu (preintegration, gyro bias), dynamic_init_velocity (velocities, gravity, ba).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "estimator/msckf/dynamic_init_ba.h"
#include "estimator/msckf/dynamic_init_geometry.h"
#include "estimator/msckf/dynamic_init_imu.h"
#include "estimator/msckf/dynamic_init_sfm.h"
#include "estimator/msckf/dynamic_init_velocity.h"
#include "estimator/msckf/initializer.h"

namespace esvio::msckf {

std::string DynamicInitializerOptions::validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!pos(window)) return "window: must be > 0";
  if (!nonneg(min_span) || min_span > window) return "min_span: must be in [0, window]";
  if (min_frames < 3) return "min_frames: must be >= 3";
  if (max_frames < min_frames) return "max_frames: must be >= min_frames";
  if (min_stereo_features < 3) return "min_stereo_features: must be >= 3";
  if (min_pose_inliers < 3) return "min_pose_inliers: must be >= 3";
  if (!pos(min_depth)) return "min_depth: must be > 0";
  if (!pos(max_depth) || max_depth <= min_depth) return "max_depth: must be > min_depth";
  if (!pos(max_stereo_px)) return "max_stereo_px: must be > 0";
  if (!pos(inlier_px)) return "inlier_px: must be > 0";
  if (!pos(huber_px)) return "huber_px: must be > 0";
  if (ransac_iterations < 0) return "ransac_iterations: must be >= 0";
  if (refine_rounds < 0) return "refine_rounds: must be >= 0";
  if (ba_iterations < 0) return "ba_iterations: must be >= 0";
  if (!nonneg(sigma_gyro_floor)) return "sigma_gyro_floor: must be >= 0";
  if (!nonneg(min_translation)) return "min_translation: must be >= 0";
  if (!nonneg(min_rotation)) return "min_rotation: must be >= 0";
  if (!pos(max_reproj_rms_px)) return "max_reproj_rms_px: must be > 0";
  if (!pos(max_rotation_residual)) return "max_rotation_residual: must be > 0";
  if (!pos(max_gravity_error)) return "max_gravity_error: must be > 0";
  if (!pos(sigma_vision_position)) return "sigma_vision_position: must be > 0";
  if (!nonneg(max_imu_extrapolation)) return "max_imu_extrapolation: must be >= 0";
  if (std::string e = prior.validate(); !e.empty()) return e;
  return "";
}

namespace {

using core::ImuSample;

/// Indices of the frames of the newest `window` seconds, subsampled evenly to at most
/// max_frames (oldest and newest kept). Empty on success, else the reason.
std::string selectFrames(const std::deque<InitFrame>& frames, const DynamicInitializerOptions& opt,
                         std::vector<size_t>* out) {
  char msg[160];
  std::vector<size_t>& idx = *out;
  if (frames.empty()) return "no frames buffered";
  const double t_new = frames.back().t_cam;
  if (!std::isfinite(t_new)) return "newest frame time is not finite";
  for (size_t i = frames.size(); i-- > 0;) {
    const double t = frames[i].t_cam;
    if (!std::isfinite(t)) return "frame time is not finite";
    if (t < t_new - opt.window) break;
    if (!idx.empty() && !(t < frames[idx.back()].t_cam)) return "frames not in time order";
    idx.push_back(i);
  }
  std::reverse(idx.begin(), idx.end());
  if (static_cast<int>(idx.size()) < opt.min_frames) {
    std::snprintf(msg, sizeof msg, "too few frames in the window (%zu < %d)", idx.size(),
                  opt.min_frames);
    return msg;
  }
  if (static_cast<int>(idx.size()) > opt.max_frames) {
    std::vector<size_t> sub;
    const int m = opt.max_frames;
    for (int j = 0; j < m; ++j)
      sub.push_back(idx[static_cast<size_t>(
          std::lround(static_cast<double>(j) * (idx.size() - 1) / (m - 1)))]);
    idx = sub;
  }
  return "";
}

}  // namespace

bool DynamicInitializer::initialize(const std::deque<core::ImuSample>& imu,
                                    const std::deque<InitFrame>& frames,
                                    const core::RigCalibration& rig, ImuState* imu_state, Mat15* P0,
                                    std::string* why, DynamicInitReport* report) const {
  using namespace dyninit;
  DynamicInitReport rep;
  char msg[160];
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    if (report) *report = rep;
    return false;
  };
  const double gravity = rig.imu.gravity_magnitude;

  // ---- Frame selection: the newest `window` seconds, subsampled to at most max_frames.
  std::vector<size_t> idx;
  if (std::string e = selectFrames(frames, opt_, &idx); !e.empty()) return fail(e);
  const int n = static_cast<int>(idx.size());
  rep.frames = n;
  rep.span = frames[idx.back()].t_cam - frames[idx.front()].t_cam;
  if (rep.span < opt_.min_span) return fail("frames span too short a time");

  // ---- IMU coverage (checked before the vision work: cheap).
  const double shift = rig.timeshift_cam_imu;
  std::vector<ImuSample> seq;
  if (!collectImu(imu, frames[idx.front()].t_cam + shift, frames[idx.back()].t_cam + shift,
                  opt_.max_imu_extrapolation, &seq))
    return fail("IMU data does not cover the frame window");

  // ---- Step 1: stereo structure from motion in W = left camera of the oldest frame.
  const StereoGeometry geo(rig, opt_);
  StereoSfm sfm(geo, opt_);
  sfm.setFrames(frames, idx, shift);
  std::vector<FrameData>& fd = sfm.frames();
  if (static_cast<int>(fd[0].stereo.size()) < opt_.min_stereo_features) {
    std::snprintf(msg, sizeof msg, "too few stereo features in the oldest frame (%zu < %d)",
                  fd[0].stereo.size(), opt_.min_stereo_features);
    return fail(msg);
  }
  if (std::string e = sfm.poseIncrementally(); !e.empty()) return fail(e);
  // Motion, checked on the incremental poses already (a resting rig in dynamic mode costs no
  // bundle adjustment); the report gets the refined values below.
  sfm.motion(&rep.translation, &rep.rotation);
  if (rep.translation < opt_.min_translation && rep.rotation < opt_.min_rotation) {
    std::snprintf(msg, sizeof msg, "too little motion (%.3f m, %.2f deg)", rep.translation,
                  rep.rotation * 180.0 / M_PI);
    return fail(msg);
  }
  sfm.refine();

  // ---- Step 2: gyro bias from the vision relative rotations (linear, re-integrated), then the
  // bundle adjustment again with the gyro's relative rotations and the bias as unknowns.
  const Pose T_ItoC0 = rig.cam[0].T_CtoI.inverse();
  std::vector<Pose> T_ItoW(n);
  auto imuPoses = [&] {
    for (int k = 0; k < n; ++k) T_ItoW[k] = fd[k].T_WtoC0.inverse() * T_ItoC0;
  };
  imuPoses();
  std::vector<std::vector<ImuSample>> pair_seq(n - 1);
  for (int k = 0; k + 1 < n; ++k)
    if (!collectImu(imu, fd[k].t_imu, fd[k + 1].t_imu, opt_.max_imu_extrapolation, &pair_seq[k]))
      return fail("IMU data does not cover the frame window");
  Vec3 bg;
  if (!fitGyroBias(pair_seq, T_ItoW, &bg)) return fail("gyro bias least squares is singular");
  if (opt_.gyro_in_ba) {
    GyroTerms gt = makeGyroTerms(preintegrate(pair_seq, bg), T_ItoC0.R(), bg,
                                 rig.imu.gyroscope_noise_density, opt_.sigma_gyro_floor);
    bundleAdjust(geo, opt_.huber_px, opt_.inlier_px, opt_.ba_iterations, &fd, &sfm.tracks(), &gt);
    bg = gt.bg;
    imuPoses();
  }
  sfm.reprojection(&rep.map_points, &rep.reproj_rms_px);
  rep.min_inliers = 1 << 30;
  for (int k = 0; k < n; ++k) rep.min_inliers = std::min(rep.min_inliers, sfm.frameInliers(k));
  if (rep.min_inliers < opt_.min_pose_inliers) {
    std::snprintf(msg, sizeof msg, "only %d inlier features in a frame after refinement (< %d)",
                  rep.min_inliers, opt_.min_pose_inliers);
    return fail(msg);
  }
  if (!(rep.reproj_rms_px <= opt_.max_reproj_rms_px)) {
    std::snprintf(msg, sizeof msg, "reprojection RMS %.2f px above %.2f px", rep.reproj_rms_px,
                  opt_.max_reproj_rms_px);
    return fail(msg);
  }
  sfm.motion(&rep.translation, &rep.rotation);
  const std::vector<Preintegrated> pre = preintegrate(pair_seq, bg);
  rep.rotation_residual = rotationResidualRms(pre, T_ItoW);
  if (!(rep.rotation_residual <= opt_.max_rotation_residual)) {
    std::snprintf(msg, sizeof msg, "IMU / vision rotation residual %.4f rad above %.4f rad",
                  rep.rotation_residual, opt_.max_rotation_residual);
    return fail(msg);
  }

  // ---- Step 3: velocities, gravity (and ba) in W: linear least squares, then |g| known.
  VelocityGravity vg;
  const std::string e =
      solveVelocityGravity(pre, T_ItoW, gravity, rig.imu.accelerometer_noise_density, opt_, &vg);
  rep.gravity_magnitude = vg.gravity_magnitude;
  if (!e.empty()) return fail(e);
  const Vec3& gdir = vg.g_dir;

  // ---- Output at the newest frame, G gravity-aligned (z up), yaw as the static initialiser.
  const Mat3 R_INtoW = T_ItoW[n - 1].R();
  const Mat3 R_GtoI = gravityAlignedR_GtoI(-(R_INtoW.transpose() * gdir));
  const Mat3 R_ItoG = R_GtoI.transpose();
  const Mat3 R_WtoG = R_ItoG * R_INtoW.transpose();
  ImuState s;
  s.t = fd[n - 1].t_imu;
  s.q_ItoG = Quat(R_ItoG).normalized();
  s.v_IinG = R_WtoG * vg.v_IinW[n - 1];
  s.bg = bg;
  s.ba = vg.ba;
  if (!s.q_ItoG.coeffs().allFinite() || !s.v_IinG.allFinite() || !s.bg.allFinite() ||
      !s.ba.allFinite())
    return fail("non-finite initial state");
  *imu_state = s;
  *P0 = gravityAlignedPrior(R_GtoI, opt_.prior);
  rep.g_W = vg.g_W;
  for (int k = 0; k < n; ++k) {
    rep.t_imu.push_back(fd[k].t_imu);
    rep.T_ItoW.push_back(T_ItoW[k]);
    rep.v_IinW.push_back(vg.v_IinW[k]);
  }
  if (why) why->clear();
  if (report) *report = rep;
  return true;
}

}  // namespace esvio::msckf
