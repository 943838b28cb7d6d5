#pragma once
// Synthetic IMU measurements from a ground-truth spline (Kalibr / OpenVINS noise model).
//
//   a_m = R_ItoG^T (a_IinG - g_G) + b_a + n_a,   n_a ~ N(0, (sigma_a / sqrt(dt))^2)
//   w_m = w_IinI                 + b_g + n_g,   n_g ~ N(0, (sigma_g / sqrt(dt))^2)
//   b_{k+1} = b_k + N(0, (sigma_bw * sqrt(dt))^2)            (bias random walk per sample)
// with sigma_a/g = noise densities and sigma_bw = random walks of core::ImuNoise, dt = 1 / rate.
// Sample k is at t_begin + k / rate (computed, not accumulated) and uses bias b_k, b_0 = initial.
//
// Clocks: the samples are stamped in the spline's clock, taken to be the IMU clock. To simulate
// a camera-IMU time offset td = RigCalibration::timeshift_cam_imu (Kalibr: t_imu = t_cam + td),
// the caller renders camera frames / events at the true instant tau = pose(tau) and stamps them
// t_cam = tau - td; the IMU stream is not touched.
//
// Determinism: two independent PortableRng streams (white noise, bias walk) derived from `seed`,
// so switching one effect on or off does not change the other's realisation.
#include <cstdint>
#include <string>
#include <vector>

#include "estimator/core/imu.h"
#include "simulator/motion/portable_rng.h"
#include "simulator/motion/se3_spline.h"

namespace esvio::sim {

struct ImuSynthOptions {
  /// Densities and random walks are used; noise.update_rate and noise.gravity_magnitude are NOT
  /// (the sampling rate is `rate`, gravity is `gravity_G`).
  core::ImuNoise noise;
  double rate = 1000.0;                                 ///< Hz
  core::Vec3 gravity_G{0.0, 0.0, -9.81};                ///< m/s^2, gravity in G
  core::Vec3 initial_bg = core::Vec3::Zero();           ///< rad/s
  core::Vec3 initial_ba = core::Vec3::Zero();           ///< m/s^2
  bool enable_noise = true;                             ///< white measurement noise
  bool enable_bias_walk = true;                         ///< bias random walk
  std::uint64_t seed = 1;

  /// Empty when valid, else "field: reason" for the first bad field.
  std::string validate() const;
};

/// Ground-truth IMU biases at one sample.
struct ImuBias {
  double t = 0.0;
  core::Vec3 bg = core::Vec3::Zero();
  core::Vec3 ba = core::Vec3::Zero();
};

struct ImuSynthResult {
  std::vector<core::ImuSample> samples;
  std::vector<ImuBias> biases;  ///< biases[k] is the bias inside samples[k]
};

class ImuSynthesizer {
 public:
  /// Throws std::invalid_argument("ImuSynthOptions.<field>: ...") for invalid options.
  explicit ImuSynthesizer(const ImuSynthOptions& options);

  /// Samples over the spline's whole range [t0, t1].
  ImuSynthResult synthesize(const Se3Spline& traj) const;
  /// Samples over [t_begin, t_end] (must lie inside the spline's range).
  ImuSynthResult synthesize(const Se3Spline& traj, double t_begin, double t_end) const;

  /// Noise-free, bias-free measurement at time t.
  core::ImuSample ideal(const Se3Spline& traj, double t) const;

  const ImuSynthOptions& options() const { return options_; }

 private:
  ImuSynthOptions options_;
};

/// The samples of ImuSynthesizer::synthesize(traj, t_begin, t_end) one at a time, the same values
/// in the same order (synthesize is built on it), so that a long simulation holds none of them
/// ahead of time. Keeps a reference to `traj`, which must outlive it.
class ImuStream {
 public:
  /// Throws std::invalid_argument as synthesize does.
  ImuStream(const ImuSynthesizer& synth, const Se3Spline& traj, double t_begin, double t_end);

  /// The next sample and the bias inside it; false when all have been given.
  bool next(core::ImuSample* sample, ImuBias* bias);
  bool done() const { return k_ >= n_; }
  /// Time of the sample next() gives next (valid while !done()).
  double nextTime() const;
  std::size_t given() const { return k_; }
  std::size_t size() const { return n_; }

 private:
  ImuSynthesizer synth_;
  const Se3Spline* traj_;
  double t_begin_, t_end_, dt_;
  std::size_t n_ = 0, k_ = 0;
  double sig_g_, sig_a_, sig_bg_, sig_ba_;
  PortableRng rng_noise_, rng_bias_;
  core::Vec3 bg_, ba_;
};

}  // namespace esvio::sim
