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

namespace {
void checkRange(const Se3Spline& traj, double t_begin, double t_end) {
  if (traj.empty()) throw std::invalid_argument("ImuSynthesizer: empty trajectory");
  if (!std::isfinite(t_begin) || !std::isfinite(t_end) || t_end < t_begin)
    throw std::invalid_argument("ImuSynthesizer: need finite t_begin <= t_end");
  if (!traj.contains(t_begin) || !traj.contains(t_end))
    throw std::invalid_argument("ImuSynthesizer: [t_begin, t_end] outside the trajectory range");
}
}  // namespace

ImuSynthResult ImuSynthesizer::synthesize(const Se3Spline& traj, double t_begin,
                                          double t_end) const {
  ImuStream stream(*this, traj, t_begin, t_end);
  ImuSynthResult out;
  out.samples.reserve(stream.size());
  out.biases.reserve(stream.size());
  core::ImuSample s;
  ImuBias b;
  while (stream.next(&s, &b)) {
    out.samples.push_back(s);
    out.biases.push_back(b);
  }
  return out;
}

ImuStream::ImuStream(const ImuSynthesizer& synth, const Se3Spline& traj, double t_begin,
                     double t_end)
    : synth_(synth),
      traj_(&traj),
      t_begin_(t_begin),
      t_end_(t_end),
      dt_(1.0 / synth.options().rate),
      rng_noise_(PortableRng::mixSeed(synth.options().seed, 1)),
      rng_bias_(PortableRng::mixSeed(synth.options().seed, 2)) {
  checkRange(traj, t_begin, t_end);
  const ImuSynthOptions& o = synth_.options();
  n_ = static_cast<std::size_t>(std::floor((t_end - t_begin) * o.rate + 1e-9)) + 1;
  const core::ImuNoise& nz = o.noise;
  sig_g_ = nz.gyroscope_noise_density / std::sqrt(dt_);
  sig_a_ = nz.accelerometer_noise_density / std::sqrt(dt_);
  sig_bg_ = nz.gyroscope_random_walk * std::sqrt(dt_);
  sig_ba_ = nz.accelerometer_random_walk * std::sqrt(dt_);
  bg_ = o.initial_bg;
  ba_ = o.initial_ba;
}

double ImuStream::nextTime() const {
  return std::min(t_begin_ + static_cast<double>(k_) * dt_, t_end_);
}

bool ImuStream::next(core::ImuSample* sample, ImuBias* bias) {
  if (done()) return false;
  auto normal3 = [](PortableRng& r) {
    const double x = r.normal(), y = r.normal(), z = r.normal();
    return Vec3(x, y, z);
  };
  const ImuSynthOptions& o = synth_.options();
  const double t = nextTime();
  core::ImuSample s = synth_.ideal(*traj_, t);
  s.w += bg_;
  s.a += ba_;
  if (o.enable_noise) {
    // Gyro first, then accelerometer: fixed draw order for reproducibility.
    const Vec3 ng = normal3(rng_noise_);
    const Vec3 na = normal3(rng_noise_);
    s.w += sig_g_ * ng;
    s.a += sig_a_ * na;
  }
  *sample = s;
  *bias = {t, bg_, ba_};
  if (o.enable_bias_walk) {
    const Vec3 wg = normal3(rng_bias_);
    const Vec3 wa = normal3(rng_bias_);
    bg_ += sig_bg_ * wg;
    ba_ += sig_ba_ * wa;
  }
  ++k_;
  return true;
}

}  // namespace esvio::sim
