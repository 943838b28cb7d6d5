#pragma once
// Deterministic helpers for the eval tests and the example generator: a platform-independent
// Gaussian (std::normal_distribution is implementation-defined) and smooth synthetic motion.
#include <cmath>
#include <cstdint>
#include <random>

#include "estimator/core/pose.h"

namespace esvio::test {

/// Standard normal samples from mt19937_64 (fully specified by the C++ standard) via Box-Muller.
class Gauss {
 public:
  explicit Gauss(std::uint64_t seed) : rng_(seed) {}
  double uniform() {  // (0, 1): 53 random bits, never 0
    return (static_cast<double>(rng_() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double operator()() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    const double phi = 2.0 * M_PI * uniform();
    spare_ = r * std::sin(phi);
    have_spare_ = true;
    return r * std::cos(phi);
  }
  core::Vec3 vec3(double sigma) {
    const double x = (*this)(), y = (*this)(), z = (*this)();
    return sigma * core::Vec3(x, y, z);
  }

 private:
  std::mt19937_64 rng_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

/// Smooth 6-DoF motion T_ItoG(t): a Lissajous loop of size ~ 2ax x 2ay x 2az metres with the body
/// a slowly turning heading and gentle roll/pitch oscillations.
struct SmoothMotion {
  double ax = 6.0, ay = 5.0, az = 0.6;
  double wx = 0.31, wy = 0.47, wz = 0.23;  // rad/s
  core::Pose at(double t) const {
    const core::Vec3 p(ax * std::sin(wx * t), ay * std::sin(wy * t + 0.7), 1.2 + az * std::sin(wz * t));
    const double yaw = 1.5 * std::sin(0.13 * t) + 0.2 * t;
    const double roll = 0.15 * std::sin(0.9 * t);
    const double pitch = 0.10 * std::sin(0.6 * t + 0.3);
    const core::Quat q = Eigen::AngleAxisd(yaw, core::Vec3::UnitZ()) *
                         Eigen::AngleAxisd(pitch, core::Vec3::UnitY()) *
                         Eigen::AngleAxisd(roll, core::Vec3::UnitX());
    return core::Pose(q, p);
  }
};

}  // namespace esvio::test
