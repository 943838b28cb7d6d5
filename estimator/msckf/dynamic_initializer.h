#pragma once
// Dynamic initialisation (moving start) from a short window of stereo frames and the IMU.
// Stereo gives metric scale, so no scale unknown is needed (unlike monocular VINS-Mono / OpenVINS
// dynamic init):
//  1. Vision (frame W = left camera of the oldest frame of the window): every stereo-matched
//     feature of a frame is triangulated in its left camera (two-ray least squares + Gauss-Newton
//     on the pixel error of both cameras). Frame k's pose T_WtoC0 comes from the map points it
//     sees: RANSAC over 3-point Umeyama hypotheses (core/umeyama.h) from the 3D-3D pairs (points of
//     the map against the frame's own stereo points; the previous pose is one more hypothesis),
//     scored by pixel reprojection in both cameras, then robust Gauss-Newton on the reprojection
//     error. After each frame its points are re-intersected with all their views; at the end a
//     bundle adjustment (Levenberg-Marquardt, Schur complement on the points, the oldest frame
//     fixed as the gauge) refines all poses and points jointly.
//  2. Gyro bias: IMU poses T_ItoW = T_C0toW T_ItoC0; for each consecutive pair the gyro-integrated
//     rotation (Propagator::step, the filter's own discrete model) must equal the vision relative
//     rotation: Log(dR_imu(bg)^T dR_vis) = J_bg dbg, J_bg = d dtheta / d bg of the integration
//     (OpenVINS / VINS-Mono gyro-bias step). Linear least squares, iterated with re-integration.
//     Then the bundle adjustment once more with these gyro relative rotations as residuals
//     (sigma from the gyro noise density plus a floor) and bg as an unknown: vision alone leaves
//     a rotation / translation / depth ambiguity of 1-3 mrad and 5-10 mm per frame at 1 px noise
//     (measured), which would dominate the gravity error; the gyro pins the rotations up to a
//     bias ramp (gravity error 2.5x smaller, measured).
//  3. Velocities v_k (in W) of every frame, gravity g_W and the accelerometer bias ba, with the
//     pair preintegration (dp, dv: integrated in I_k with zero gravity and ba = 0, first-order
//     in ba through J_p_ba, J_v_ba):
//        p_{k+1} - p_k - R_k (dp_k + J_p_ba ba) = v_k dt + g dt^2 / 2,
//        R_k (dv_k + J_v_ba ba) = v_{k+1} - v_k - g dt,      ba / sigma_ba = 0 (prior),
//     rows weighted by the vision position std and the IMU velocity std. First unconstrained
//     (|g_W| checks the solution), then with |g| known: g = |g| (b + B dg), B a tangent basis of
//     the current direction b, re-solved for (v, dg) a few times (VINS-Mono's RefineGravity).
//  4. Output at the newest frame (t_imu = t_cam + timeshift_cam_imu): R_ItoG with G gravity-
//     aligned, z up, yaw as the static initialiser (gravityAlignedR_GtoI), p = 0, v = R_WtoG v_N,
//     bg, ba from step 3 (held near 0 by its prior where it is not separable from the tilt), and
//     a prior from the option stds.
// Rejections (false + a one-line reason): too few frames / time span, IMU not covering the
// window, too few stereo features, a frame that cannot be posed, too little motion (checked on
// the incremental poses, before the bundle adjustments: a resting rig is cheap), a large
// reprojection or rotation residual, gravity magnitude far from the rig's, non-finite results.
// Deterministic: RANSAC uses a fixed-seed std::mt19937_64 with modulo sampling.
// Files (internal to the msckf library, namespace dyninit): step 1 dynamic_init_geometry.h,
// dynamic_init_sfm.h, dynamic_init_ba.h; step 2 dynamic_init_imu.h (+ the gyro bundle
// adjustment); step 3 dynamic_init_velocity.h; dynamic_initializer.cpp runs them in order.
#include <deque>
#include <string>
#include <vector>

#include "estimator/core/imu.h"
#include "estimator/core/rig.h"
#include "estimator/msckf/feature_database.h"
#include "estimator/msckf/prior_stds.h"
#include "estimator/msckf/state.h"

namespace esvio::msckf {

/// One buffered stereo frame: camera time and the raw (distorted) pixel observations of both
/// cameras (FeatureObservation::t should equal t_cam; others are ignored).
struct InitFrame {
  double t_cam = 0.0;
  std::vector<FeatureObservation> obs;
};

struct DynamicInitializerOptions {
  /// s (camera time): frames in [t_newest - window, t_newest] are used. Measured (README): with
  /// 1 px noise, 0.5 s gives 2x the gravity and 1.4x the velocity error of 1 s on hand-held
  /// starts; on a driving start (far points, forward motion, almost no rotation) a 0.8 s window
  /// leaves 0.35-1.7 deg of tilt and 2 s 0.04-0.3 deg, so the default is 2 s.
  double window = 2.0;
  double min_span = 1.9;         ///< s, newest minus oldest frame time actually used
  int min_frames = 6;            ///< frames in the window
  int max_frames = 40;           ///< more are subsampled evenly (oldest and newest kept)
  int min_stereo_features = 20;  ///< triangulated stereo points in the oldest frame
  int min_pose_inliers = 15;     ///< map points within inlier_px in every frame
  double min_depth = 0.2;        ///< m, stereo points (in both cameras)
  double max_depth = 40.0;       ///< m
  double max_stereo_px = 3.0;    ///< pixel error of a stereo triangulation in either camera
  double inlier_px = 3.0;        ///< RANSAC / final inlier bound on the reprojection error
  double huber_px = 1.5;         ///< Huber threshold of the robust Gauss-Newton steps
  int ransac_iterations = 64;
  int refine_rounds = 2;   ///< bundle-adjustment rounds (observation gate re-selected)
  int ba_iterations = 15;  ///< Levenberg-Marquardt iterations per round
  /// Final bundle adjustment with the gyro relative rotations and the gyro bias (step 2).
  bool gyro_in_ba = true;
  /// rad, added in quadrature to the gyro noise of one frame pair (model errors: time offset,
  /// bias walk, interpolation).
  double sigma_gyro_floor = 2e-4;
  /// Motion: the window is rejected when the camera moved less than min_translation AND rotated
  /// less than min_rotation (a resting rig is the static initialiser's job).
  double min_translation = 0.05;         ///< m
  double min_rotation = 0.087;           ///< rad (5 deg)
  double max_reproj_rms_px = 2.0;        ///< RMS per pixel coordinate of the inlier observations
  double max_rotation_residual = 0.01;   ///< rad, RMS of Log(dR_imu^T dR_vis) after the bias fit
  double max_gravity_error = 0.5;        ///< m/s^2, | |g_W| - g | of the unconstrained solution
  double sigma_vision_position = 0.003;  ///< m, weight of the position rows of step 3
  double max_imu_extrapolation = 0.02;   ///< s the first / last IMU sample may be held
  /// Prior standard deviations of the output (measured errors: see the README): tilt 6 mrad,
  /// velocity 3 cm/s, bg 3e-3 rad/s, yaw and position 1e-3 (gauge), ba 0.05 m/s^2 (also the
  /// zero-mean prior of ba in step 3).
  PriorStds prior{.sigma_tilt = 0.006, .sigma_velocity = 0.03, .sigma_bg = 0.003};
  /// Estimate ba in step 3 (with the prior.sigma_ba prior); off: ba = 0 and its prior is noise of
  /// the velocity rows.
  bool estimate_ba = true;
  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

/// What the last successful (or the failing) run measured, for tests and logs.
struct DynamicInitReport {
  int frames = 0;       ///< frames used
  int map_points = 0;   ///< triangulated points in the window
  int min_inliers = 0;  ///< smallest per-frame inlier count
  double span = 0.0;    ///< s
  double reproj_rms_px = 0.0;
  double rotation_residual = 0.0;  ///< rad
  double gravity_magnitude = 0.0;  ///< |g_W| of the unconstrained least squares
  double translation = 0.0;        ///< m, camera displacement oldest -> newest
  double rotation = 0.0;           ///< rad
  std::vector<double> t_imu;       ///< IMU time of every used frame
  std::vector<Pose> T_ItoW;        ///< IMU pose of every used frame in W (left cam of the oldest)
  std::vector<Vec3> v_IinW;        ///< velocity of every used frame in W
  Vec3 g_W = Vec3::Zero();         ///< gravity in W (|g| constrained)
};

class DynamicInitializer {
 public:
  explicit DynamicInitializer(const DynamicInitializerOptions& opt = {}) : opt_(opt) {}

  /// imu: time-ordered samples covering the window (IMU clock); frames: time-ordered, newest
  /// last (only the newest `window` seconds are used); rig: cameras, T_CtoI, timeshift_cam_imu,
  /// imu.gravity_magnitude. On success fills *imu_state (at the newest frame's IMU time) and *P0.
  bool initialize(const std::deque<core::ImuSample>& imu, const std::deque<InitFrame>& frames,
                  const core::RigCalibration& rig, ImuState* imu_state, Mat15* P0,
                  std::string* why = nullptr, DynamicInitReport* report = nullptr) const;

  const DynamicInitializerOptions& options() const { return opt_; }

 private:
  DynamicInitializerOptions opt_;
};

}  // namespace esvio::msckf
