#pragma once
// IMU propagation of the MSCKF state (paper eqs. 9-11).
//
// Mean: the discrete model for measurements that vary linearly between two IMU samples
// (trapezoidal rule, second-order accurate), with right-perturbed R_ItoG:
//   w = (w0 + w1)/2 - bg,   R1 = R0 Exp(w dt)
//   v1 = v0 + g dt + (R0 (a0 - ba) + R1 (a1 - ba)) dt / 2
//   p1 = p0 + (v0 + v1) dt / 2
// Covariance: P = Phi P Phi^T + Q (eq. 11). Phi is the exact Jacobian of that discrete map (so it
// matches finite differences of predict()). Q comes from Kalibr's continuous densities: the
// measurement white noise of one step has variance sigma^2 / dt and enters through the noise
// Jacobian G (entries ~ dt), giving Q ~ sigma^2 dt; the bias random walks add sigma_b^2 dt.
#include <deque>
#include <string>

#include "estimator/core/imu.h"
#include "estimator/msckf/state.h"

namespace esvio::msckf {

struct PropagatorOptions {
  core::ImuNoise noise;  ///< Kalibr densities; gravity_magnitude is taken from here
  /// Largest time the last (or first) IMU sample may be held constant to reach a target [s].
  double max_extrapolation = 0.02;
  /// Samples older than this behind the state time are dropped from the buffer [s].
  double buffer_keep = 1.0;
  /// Two consecutive samples further apart than this are a gap in the IMU stream [s]: the
  /// propagator refuses to integrate across it (one trapezoid over a gap is not a motion model),
  /// and the Msckf resets (msckf.h). 20x the interval of a 200 Hz IMU.
  double max_gap = 0.1;
  std::string validate() const;
};

/// d = a [-] b in the 15-dof IMU error order (dtheta = Log(R_b^T R_a)).
Vec15 imuBoxminus(const ImuState& a, const ImuState& b);

class Propagator {
 public:
  explicit Propagator(const PropagatorOptions& opt = {});

  /// Buffers a sample. Returns false (sample ignored) when not finite or not strictly after the
  /// previous sample.
  bool feedImu(const core::ImuSample& m);

  /// Propagates s.imu and s.P from s.imu.t to t_imu (>= s.imu.t) using the buffered samples,
  /// linearly interpolated at both ends (core/imu_interpolation.h). w_hat (optional) receives the
  /// bias-corrected angular velocity at t_imu (for clone augmentation). False, and the state
  /// untouched, when the buffer does not cover [s.imu.t, t_imu] within max_extrapolation or has
  /// a gap longer than max_gap there.
  bool propagateTo(State& s, double t_imu, Vec3* w_hat = nullptr);
  /// Largest interval between consecutive buffered samples that bracket [t0, t1] (0 when the
  /// buffer does not reach). propagateTo refuses when it exceeds max_gap.
  double largestGap(double t0, double t1) const;

  /// Mean-only propagation (for a pose query between frames); same model and the same refusals
  /// (coverage, gaps) as propagateTo.
  bool predictMean(const ImuState& x, double t_imu, ImuState* out) const;

  /// One step of the discrete model from x (at time m0.t) to m1.t. Phi and Q optional.
  static ImuState step(const ImuState& x, const core::ImuSample& m0, const core::ImuSample& m1,
                       double gravity, const core::ImuNoise* noise, Mat15* Phi, Mat15* Q);

  /// Interpolated measurement at time t (core::imuAt; false when t is outside the tolerated
  /// range).
  bool interpolate(double t, core::ImuSample* out) const;

  const std::deque<core::ImuSample>& buffer() const { return buf_; }
  const PropagatorOptions& options() const { return opt_; }

  /// Drops samples older than t_state - buffer_keep (keeping one at or before it so
  /// interpolation still brackets). propagateTo calls it; the facade also calls it while it
  /// waits for initialisation, so the buffer stays bounded.
  void prune(double t_state);

 private:
  bool collect(double t0, double t1, std::vector<core::ImuSample>* seq) const;

  PropagatorOptions opt_;
  std::deque<core::ImuSample> buf_;
};

}  // namespace esvio::msckf
