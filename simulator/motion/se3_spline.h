#pragma once
// Continuous-time ground-truth trajectory of the IMU body: T_ItoG(t) = (q_ItoG(t), p_IinG(t)).
//
// Representation: the SO(3) x R^3 split, not a joint SE(3) spline.
//  * rotation  : uniform cumulative cubic B-spline on SO(3) (Kim et al. 1995; derivatives after
//                Sommer et al., "Efficient Derivative Computation for Cumulative B-Splines on Lie
//                Groups", CVPR 2020):  R(t) = R_i * prod_{j=1..3} Exp(lambda_j(s) d_j),
//                d_j = Log(R_{i+j-1}^T R_{i+j});
//  * position  : ordinary uniform cubic B-spline in R^3, p(t) = sum_j B_j(s) c_{i+j}.
// Why split: with a joint SE(3) spline the translation is coupled to the rotation (screw motion),
// so the world-frame acceleration a_IinG, which is exactly what an accelerometer simulator needs,
// has no simple closed form and straight-line motion while rotating is not representable by a
// straight control polygon. With the split, a_IinG = sum_j B_j''(s) c_{i+j} / dt^2 is exact and
// cheap, and the body angular velocity/acceleration follow the Sommer recursion. Both parts are
// C2 (cubic B-splines), so the IMU signals (a, w) are C0 and their derivatives bounded.
//
// Knots: control point k is "centred" at t0 + (k-1)*dt; segment i (i = 0..N-4) covers
// [t0 + i dt, t0 + (i+1) dt] and uses control points i..i+3, so N control points give the valid
// range [t0, t1] = [t0, t0 + (N-3) dt]. Evaluating outside [t0, t1] (beyond a 1e-9 * dt slack,
// which is clamped) throws std::out_of_range.
#include <cstddef>
#include <vector>

#include "estimator/core/pose.h"

namespace esvio::sim {

/// Everything about the motion at one instant, from one evaluation of the spline.
struct Kinematics {
  core::Pose T_ItoG;                           ///< p_IinG, q_ItoG
  core::Vec3 v_IinG = core::Vec3::Zero();      ///< d/dt p_IinG
  core::Vec3 a_IinG = core::Vec3::Zero();      ///< d^2/dt^2 p_IinG (no gravity)
  core::Vec3 w_IinI = core::Vec3::Zero();      ///< body angular velocity: R^T dR/dt = [w]x
  core::Vec3 alpha_IinI = core::Vec3::Zero();  ///< d/dt w_IinI (equals R^T d/dt w_IinG)
};

/// Result of Se3Spline::fit(): residuals of the fitted spline at the input samples.
struct SplineFitReport {
  std::size_t num_samples = 0;
  std::size_t num_control_points = 0;
  double dt_knot = 0.0;           ///< knot spacing actually used (<= requested, see fit())
  double rms_position = 0.0;      ///< m, RMS of |p(t_k) - p_k|
  double max_position = 0.0;      ///< m
  double rms_rotation = 0.0;      ///< rad, RMS of |Log(R_k^T R(t_k))|
  double max_rotation = 0.0;      ///< rad
  int rotation_iterations = 0;    ///< Levenberg-Marquardt iterations on SO(3)
  bool rotation_converged = false;
};

class Se3Spline {
 public:
  /// Empty spline (no valid range); evaluating it throws std::logic_error.
  Se3Spline() = default;

  /// Spline with the given control poses (T_ItoG of each control point, >= 4 of them), knot
  /// spacing dt_knot > 0 and valid range starting at t_start. Throws std::invalid_argument
  /// naming the bad argument.
  static Se3Spline fromControlPoses(double t_start, double dt_knot,
                                    const std::vector<core::Pose>& poses);

  /// Least-squares fit to a time-sorted sampled trajectory (irregular, noisy data allowed).
  /// The spline spans exactly [samples.front().t, samples.back().t]: the number of segments is
  /// ceil(span / dt_knot) and the knot spacing is shrunk to span / segments (<= dt_knot).
  /// Cost (positions in m, rotations in rad, each part minimised separately):
  ///   mean_k |p(t_k) - p_k|^2           + smoothing * mean_i |c_{i+1} - 2 c_i + c_{i-1}|^2
  ///   mean_k |Log(R_k^T R(t_k))|^2      + smoothing * mean_i |d_{i+1} - d_i|^2
  /// where d_i = Log(R_{i-1}^T R_i) (the rotation "second difference" in the tangent space of
  /// R_i). Positions: one sparse linear solve. Rotations: Levenberg-Marquardt on SO(3) with
  /// analytic Jacobians (right perturbations R_i <- R_i Exp(delta_i)), initialised by slerp of
  /// the samples at the control times. smoothing >= 0; with 0 every knot interval must contain
  /// samples. Throws std::invalid_argument for bad input (names the sample index / argument).
  static Se3Spline fit(const core::Trajectory& samples, double dt_knot, double smoothing,
                       SplineFitReport* report = nullptr);

  core::Pose pose(double t) const;                 ///< T_ItoG
  core::Vec3 position(double t) const;             ///< p_IinG
  core::Vec3 velocity(double t) const;             ///< v_IinG
  core::Vec3 acceleration(double t) const;         ///< a_IinG, without gravity
  core::Vec3 angularVelocity(double t) const;      ///< w_IinI (body frame)
  core::Vec3 angularAcceleration(double t) const;  ///< d/dt w_IinI (body frame)
  /// All of the above at once (cheaper than calling them separately).
  Kinematics evaluate(double t) const;

  double t0() const { return t0_; }
  double t1() const { return t0_ + static_cast<double>(numSegments()) * dt_; }
  double dtKnot() const { return dt_; }
  bool empty() const { return R_.empty(); }
  bool contains(double t) const { return !empty() && t >= t0() && t <= t1(); }
  std::size_t numControlPoints() const { return R_.size(); }
  std::vector<core::Pose> controlPoses() const;

  /// Places the trajectory into another frame and clock: the result satisfies
  ///   result.pose(t + time_shift) = T_GtoW * this->pose(t)
  /// exactly (control poses are mapped by T_GtoW; body-frame rates are unchanged).
  Se3Spline transformed(const core::Pose& T_GtoW, double time_shift = 0.0) const;

  /// Ground-truth poses at t0 + k / rate, k = 0.. while <= t1 (e.g. to write a TUM file).
  core::Trajectory sample(double rate) const;

 private:
  std::size_t numSegments() const { return R_.empty() ? 0 : R_.size() - 3; }
  /// Segment index and normalised time s in [0, 1] for t (throws outside the range).
  std::size_t locate(double t, double* s) const;
  void precompute();

  double t0_ = 0.0;
  double dt_ = 1.0;
  std::vector<core::Mat3> R_;  ///< control rotations R_ItoG
  std::vector<core::Vec3> p_;  ///< control positions (in G)
  std::vector<core::Vec3> d_;  ///< d_[k] = Log(R_[k-1]^T R_[k]), d_[0] unused
};

}  // namespace esvio::sim
