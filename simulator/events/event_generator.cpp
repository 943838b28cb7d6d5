#include "simulator/events/event_generator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace esvio::sim {

std::string EventGeneratorOptions::validate() const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(C_pos) || C_pos <= 0.0) return "C_pos: must be > 0";
  if (!finite(C_neg) || C_neg <= 0.0) return "C_neg: must be > 0";
  if (!finite(threshold_mismatch) || threshold_mismatch < 0.0)
    return "threshold_mismatch: must be >= 0";
  if (!finite(threshold_noise) || threshold_noise < 0.0) return "threshold_noise: must be >= 0";
  if (!finite(min_threshold) || min_threshold <= 0.0) return "min_threshold: must be > 0";
  if (!finite(refractory_period) || refractory_period < 0.0)
    return "refractory_period: must be >= 0";
  if (!finite(log_eps) || log_eps <= 0.0) return "log_eps: must be > 0";
  if (!finite(lowpass_cutoff_hz) || lowpass_cutoff_hz < 0.0)
    return "lowpass_cutoff_hz: must be >= 0";
  return "";
}

EventGenerator::EventGenerator(int width, int height, const EventGeneratorOptions& options)
    : width_(width), height_(height), opt_(options), rng_(options.seed) {
  const std::string err = opt_.validate();
  if (!err.empty()) throw std::invalid_argument("EventGeneratorOptions." + err);
  if (width <= 0 || height <= 0) throw std::invalid_argument("EventGenerator: empty sensor");
  // Frozen mismatch, drawn once in row-major order so a seed fixes every pixel's thresholds.
  C_pos_.create(height, width, CV_64FC1);
  C_neg_.create(height, width, CV_64FC1);
  for (int i = 0; i < width * height; ++i) {
    C_pos_.ptr<double>()[i] =
        std::max(opt_.min_threshold, opt_.C_pos + opt_.threshold_mismatch * normal_(rng_));
    C_neg_.ptr<double>()[i] =
        std::max(opt_.min_threshold, opt_.C_neg + opt_.threshold_mismatch * normal_(rng_));
  }
  cur_pos_ = C_pos_.clone();
  cur_neg_ = C_neg_.clone();
  t_last_event_.assign(static_cast<size_t>(width) * height, -1e300);
}

void EventGenerator::checkImage(const cv::Mat& I) const {
  if (I.type() != CV_32FC1)
    throw std::invalid_argument("EventGenerator: intensity must be CV_32FC1");
  if (I.cols != width_ || I.rows != height_)
    throw std::invalid_argument("EventGenerator: intensity is " + std::to_string(I.cols) + "x" +
                                std::to_string(I.rows) + ", sensor is " + std::to_string(width_) +
                                "x" + std::to_string(height_));
  if (!I.isContinuous()) throw std::invalid_argument("EventGenerator: image must be continuous");
}

double EventGenerator::drawThreshold(double frozen) {
  if (opt_.threshold_noise <= 0.0) return frozen;
  return std::max(opt_.min_threshold, frozen + opt_.threshold_noise * normal_(rng_));
}

void EventGenerator::reset(const cv::Mat& intensity, double t) {
  checkImage(intensity);
  L_.create(height_, width_, CV_64FC1);
  const float* I = intensity.ptr<float>();
  double* L = L_.ptr<double>();
  for (int i = 0; i < width_ * height_; ++i) L[i] = std::log(opt_.log_eps + std::max(0.0f, I[i]));
  L_ref_ = L_.clone();
  std::fill(t_last_event_.begin(), t_last_event_.end(), -1e300);
  t_ = t;
  initialized_ = true;
}

void EventGenerator::step(const cv::Mat& intensity, double t, core::EventArray* out) {
  checkImage(intensity);
  if (!initialized_) throw std::logic_error("EventGenerator::step before reset");
  if (!(t > t_)) throw std::invalid_argument("EventGenerator: time must increase");
  const double t0 = t_, dt = t - t_;
  const float* I = intensity.ptr<float>();
  double* L = L_.ptr<double>();
  double* ref = L_ref_.ptr<double>();
  double* cp = cur_pos_.ptr<double>();
  double* cn = cur_neg_.ptr<double>();
  const double* Cp = C_pos_.ptr<double>();
  const double* Cn = C_neg_.ptr<double>();
  const bool lowpass = opt_.lowpass_cutoff_hz > 0.0;
  pending_.clear();

  for (int i = 0; i < width_ * height_; ++i) {
    const double Ii = std::max(0.0f, I[i]);
    const double L0 = L[i];
    double L1 = std::log(opt_.log_eps + Ii);
    if (lowpass) {
      // First-order photoreceptor: dL/dt = 2 pi fc(I) (L_in - L), exact for constant input.
      const double fc = opt_.lowpass_cutoff_hz * std::max(Ii, 0.05);
      L1 = L0 + (1.0 - std::exp(-2.0 * M_PI * fc * dt)) * (L1 - L0);
    }
    L[i] = L1;
    if (L1 == L0) continue;
    const double inv_slope = dt / (L1 - L0);
    // Walk the crossings in time order; only one direction is possible within a linear interval.
    const bool up = L1 > L0;
    while (true) {
      const double level = up ? ref[i] + cp[i] : ref[i] - cn[i];
      if (up ? level > L1 : level < L1) break;
      const double te = t0 + (level - L0) * inv_slope;
      if (te - t_last_event_[i] >= opt_.refractory_period) {
        pending_.push_back({te, static_cast<uint32_t>(i), static_cast<int8_t>(up ? 1 : -1)});
        t_last_event_[i] = te;
      }
      // The reference follows the crossing even inside the refractory period (the event is lost,
      // the pixel is not blind to the change afterwards).
      ref[i] = level;
      if (up)
        cp[i] = drawThreshold(Cp[i]);
      else
        cn[i] = drawThreshold(Cn[i]);
    }
  }
  // Pixels were visited in index order, so a stable sort by time gives ties by pixel index.
  std::stable_sort(pending_.begin(), pending_.end(),
                   [](const Pending& a, const Pending& b) { return a.t < b.t; });
  out->reserve(out->size() + pending_.size());
  for (const Pending& e : pending_) {
    out->push_back(core::Event{e.t, static_cast<uint16_t>(e.pixel % width_),
                               static_cast<uint16_t>(e.pixel / width_), e.p});
  }
  t_ = t;
}

}  // namespace esvio::sim

namespace esvio::sim {
bool eventGeneratorPreset(const std::string& name, EventGeneratorOptions* out) {
  EventGeneratorOptions o;
  if (name == "clean") {
  } else if (name == "default") {
    o.threshold_mismatch = 0.03;
    o.refractory_period = 1e-4;
  } else if (name == "noisy") {
    o.threshold_mismatch = 0.05;
    o.threshold_noise = 0.02;
    o.refractory_period = 1e-3;
    o.lowpass_cutoff_hz = 300.0;
  } else if (name == "extreme") {
    o.threshold_mismatch = 0.08;
    o.threshold_noise = 0.04;
    o.refractory_period = 2e-3;
    o.lowpass_cutoff_hz = 100.0;
  } else {
    return false;
  }
  o.seed = out->seed;
  *out = o;
  return true;
}
}  // namespace esvio::sim
