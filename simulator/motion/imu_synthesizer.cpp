#include "simulator/motion/imu_synthesizer.h"

#include <cmath>
#include <stdexcept>

#include "simulator/motion/portable_rng.h"

namespace esvio::sim {

using core::Vec3;

std::string ImuSynthOptions::validate() const {
  if (const std::string e = noise.validate(); !e.empty()) return "noise." + e;
  if (!std::isfinite(rate) || rate <= 0.0) return "rate: must be finite and > 0";
  if (!gravity_G.allFinite()) return "gravity_G: must be finite";
  if (!initial_bg.allFinite()) return "initial_bg: must be finite";
  if (!initial_ba.allFinite()) return "initial_ba: must be finite";
  return "";
}

ImuSynthesizer::ImuSynthesizer(const ImuSynthOptions& options) : options_(options) {
  if (const std::string e = options_.validate(); !e.empty())
    throw std::invalid_argument("ImuSynthOptions." + e);
}

core::ImuSample ImuSynthesizer::ideal(const Se3Spline& traj, double t) const {
  const Kinematics k = traj.evaluate(t);
  core::ImuSample s;
  s.t = t;
  s.w = k.w_IinI;
  // Specific force: the accelerometer measures a - g in its own frame (reads +g up at rest).
  s.a = k.T_ItoG.q.conjugate() * (k.a_IinG - options_.gravity_G);
  return s;
}

ImuSynthResult ImuSynthesizer::synthesize(const Se3Spline& traj) const {
  return synthesize(traj, traj.t0(), traj.t1());
}

ImuSynthResult ImuSynthesizer::synthesize(const Se3Spline& traj, double t_begin,
                                          double t_end) const {
  if (traj.empty()) throw std::invalid_argument("ImuSynthesizer: empty trajectory");
  if (!std::isfinite(t_begin) || !std::isfinite(t_end) || t_end < t_begin)
    throw std::invalid_argument("ImuSynthesizer: need finite t_begin <= t_end");
  if (!traj.contains(t_begin) || !traj.contains(t_end))
    throw std::invalid_argument("ImuSynthesizer: [t_begin, t_end] outside the trajectory range");
  const double rate = options_.rate;
  const double dt = 1.0 / rate;
  const auto n = static_cast<std::size_t>(std::floor((t_end - t_begin) * rate + 1e-9)) + 1;

  const core::ImuNoise& nz = options_.noise;
  const double sig_g = nz.gyroscope_noise_density / std::sqrt(dt);
  const double sig_a = nz.accelerometer_noise_density / std::sqrt(dt);
  const double sig_bg = nz.gyroscope_random_walk * std::sqrt(dt);
  const double sig_ba = nz.accelerometer_random_walk * std::sqrt(dt);
  PortableRng rng_noise(PortableRng::mixSeed(options_.seed, 1));
  PortableRng rng_bias(PortableRng::mixSeed(options_.seed, 2));
  auto normal3 = [](PortableRng& r) {
    const double x = r.normal(), y = r.normal(), z = r.normal();
    return Vec3(x, y, z);
  };

  ImuSynthResult out;
  out.samples.reserve(n);
  out.biases.reserve(n);
  Vec3 bg = options_.initial_bg, ba = options_.initial_ba;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = std::min(t_begin + static_cast<double>(k) * dt, t_end);
    core::ImuSample s = ideal(traj, t);
    s.w += bg;
    s.a += ba;
    if (options_.enable_noise) {
      // Gyro first, then accelerometer: fixed draw order for reproducibility.
      const Vec3 ng = normal3(rng_noise);
      const Vec3 na = normal3(rng_noise);
      s.w += sig_g * ng;
      s.a += sig_a * na;
    }
    out.samples.push_back(s);
    out.biases.push_back({t, bg, ba});
    if (options_.enable_bias_walk) {
      const Vec3 wg = normal3(rng_bias);
      const Vec3 wa = normal3(rng_bias);
      bg += sig_bg * wg;
      ba += sig_ba * wa;
    }
  }
  return out;
}

}  // namespace esvio::sim
