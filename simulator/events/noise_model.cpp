#include "simulator/events/noise_model.h"

#include "simulator/events/time_sort.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace esvio::sim {

std::string NoiseOptions::validate() const {
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!nonneg(shot_rate_hz)) return "shot_rate_hz: must be >= 0";
  if (!nonneg(shot_dark_gain)) return "shot_dark_gain: must be >= 0";
  if (!nonneg(leak_rate_hz)) return "leak_rate_hz: must be >= 0";
  if (!nonneg(hot_pixel_fraction) || hot_pixel_fraction > 1.0)
    return "hot_pixel_fraction: must be in [0, 1]";
  if (!nonneg(hot_pixel_rate_hz)) return "hot_pixel_rate_hz: must be >= 0";
  if (!nonneg(timestamp_jitter)) return "timestamp_jitter: must be >= 0";
  if (!nonneg(drop_probability) || drop_probability >= 1.0)
    return "drop_probability: must be in [0, 1)";
  return "";
}

namespace {
// One row per preset (what each imitates: noise_model.h); fields not named stay at their
// defaults (no noise, default seed).
struct Preset {
  const char* name;
  NoiseOptions options;
};
const std::vector<Preset>& presets() {
  static const std::vector<Preset> kPresets = {
      {"clean", {}},
      {"default",
       {.shot_rate_hz = 0.1,
        .shot_dark_gain = 1.0,
        .leak_rate_hz = 0.05,
        .hot_pixel_fraction = 1e-4,
        .hot_pixel_rate_hz = 50.0,
        .timestamp_jitter = 50e-6}},
      {"noisy",
       {.shot_rate_hz = 1.0,
        .shot_dark_gain = 3.0,
        .leak_rate_hz = 0.2,
        .hot_pixel_fraction = 5e-4,
        .hot_pixel_rate_hz = 200.0,
        .timestamp_jitter = 200e-6,
        .drop_probability = 0.01}},
      {"extreme",
       {.shot_rate_hz = 5.0,
        .shot_dark_gain = 5.0,
        .leak_rate_hz = 0.5,
        .hot_pixel_fraction = 1e-3,
        .hot_pixel_rate_hz = 1000.0,
        .timestamp_jitter = 1e-3,
        .drop_probability = 0.05}},
      // Measured by esvio_noise_report on ../shared/data/events (simulator/README.md, "Noise
      // presets against real sensors"): background = the isolated-event rate, split into shot
      // (balanced) and leak (ON) by its ON share; hot pixels as found. Jitter is not measurable
      // from one camera's stream: the default's.
      {"prophesee_gen3",
       {.shot_rate_hz = 0.01,
        .leak_rate_hz = 0.08,
        .hot_pixel_fraction = 5e-5,
        .hot_pixel_rate_hz = 3000.0,
        .timestamp_jitter = 50e-6}},
      {"dvxplorer",
       {.shot_rate_hz = 1.25,
        .hot_pixel_fraction = 1.3e-3,
        .hot_pixel_rate_hz = 75.0,
        .timestamp_jitter = 50e-6}},
  };
  return kPresets;
}
}  // namespace

std::string noisePresetList() {
  std::string s;
  for (const Preset& p : presets()) s += (s.empty() ? "" : ", ") + std::string(p.name);
  return s;
}

bool noisePreset(const std::string& name, NoiseOptions* out) {
  for (const Preset& p : presets())
    if (name == p.name) {
      *out = p.options;
      return true;
    }
  return false;
}

NoiseInjector::NoiseInjector(int width, int height, const NoiseOptions& options)
    : width_(width), height_(height), opt_(options), rng_(options.seed) {
  const std::string err = opt_.validate();
  if (!err.empty()) throw std::invalid_argument("NoiseOptions." + err);
  // Hot pixels: a fixed random subset, chosen once (partial Fisher-Yates over pixel indices).
  const uint32_t n = static_cast<uint32_t>(width) * static_cast<uint32_t>(height);
  const uint32_t n_hot = static_cast<uint32_t>(std::llround(opt_.hot_pixel_fraction * n));
  if (n_hot > 0) {
    std::vector<uint32_t> idx(n);
    for (uint32_t i = 0; i < n; ++i) idx[i] = i;
    for (uint32_t i = 0; i < n_hot; ++i) {
      std::uniform_int_distribution<uint32_t> pick(i, n - 1);
      std::swap(idx[i], idx[pick(rng_)]);
    }
    hot_pixels_.assign(idx.begin(), idx.begin() + n_hot);
    std::sort(hot_pixels_.begin(), hot_pixels_.end());
  }
}

void NoiseInjector::addEvent(double t, uint32_t pixel, int8_t p, EventLabel label) {
  buffer_.push_back({t, static_cast<uint16_t>(pixel % width_),
                     static_cast<uint16_t>(pixel / width_), p, static_cast<uint8_t>(label)});
}

void NoiseInjector::apply(double t0, double t1, const cv::Mat& intensity, core::EventArray* events,
                          std::vector<uint8_t>* labels, const std::vector<uint8_t>* input_labels) {
  if (!(t1 > t0)) throw std::invalid_argument("NoiseInjector: empty interval");
  if (input_labels && input_labels->size() != events->size())
    throw std::invalid_argument("NoiseInjector: one input label per event expected");
  const bool have_I = !intensity.empty();
  if (have_I &&
      (intensity.type() != CV_32FC1 || intensity.cols != width_ || intensity.rows != height_))
    throw std::invalid_argument("NoiseInjector: intensity must be CV_32FC1 of the sensor size");
  const double dt = t1 - t0;
  const uint32_t n_pix = static_cast<uint32_t>(width_) * static_cast<uint32_t>(height_);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::uniform_int_distribution<uint32_t> any_pixel(0, n_pix - 1);
  auto time_in = [&]() { return t0 + dt * (1.0 - u01(rng_)); };  // in (t0, t1]
  auto polarity = [&]() { return static_cast<int8_t>(u01(rng_) < 0.5 ? -1 : 1); };

  buffer_.clear();
  for (size_t i = 0; i < events->size(); ++i)
    buffer_.push_back(
        {events->t[i], events->x[i], events->y[i], events->p[i],
         input_labels ? (*input_labels)[i] : static_cast<uint8_t>(EventLabel::kSignal)});

  // Shot noise: a Poisson process per pixel is a Poisson number of events over the sensor at
  // uniform pixels and times. The dark dependence is applied by thinning from the peak rate.
  if (opt_.shot_rate_hz > 0.0) {
    const double peak = opt_.shot_rate_hz * (1.0 + opt_.shot_dark_gain);
    std::poisson_distribution<long> count(peak * n_pix * dt);
    const long n = count(rng_);
    for (long k = 0; k < n; ++k) {
      const uint32_t px = any_pixel(rng_);
      const double t = time_in();
      const int8_t p = polarity();
      const double accept = u01(rng_);
      double rate = peak;
      if (have_I) {
        const double I = std::clamp(static_cast<double>(intensity.ptr<float>()[px]), 0.0, 1.0);
        rate = opt_.shot_rate_hz * (1.0 + opt_.shot_dark_gain * (1.0 - I));
      }
      if (accept * peak < rate) addEvent(t, px, p, EventLabel::kShot);
    }
  }
  if (opt_.leak_rate_hz > 0.0) {
    std::poisson_distribution<long> count(opt_.leak_rate_hz * n_pix * dt);
    const long n = count(rng_);
    for (long k = 0; k < n; ++k) {
      const uint32_t px = any_pixel(rng_);
      addEvent(time_in(), px, 1, EventLabel::kLeak);
    }
  }
  if (opt_.hot_pixel_rate_hz > 0.0) {
    std::poisson_distribution<long> count(opt_.hot_pixel_rate_hz * dt);
    for (uint32_t px : hot_pixels_) {
      const long n = count(rng_);
      for (long k = 0; k < n; ++k) {
        const double t = time_in();
        addEvent(t, px, polarity(), EventLabel::kHotPixel);
      }
    }
  }
  if (opt_.timestamp_jitter > 0.0) {
    std::normal_distribution<double> jitter(0.0, opt_.timestamp_jitter);
    for (Tagged& e : buffer_) e.t = std::clamp(e.t + jitter(rng_), std::nextafter(t0, t1), t1);
  }
  if (opt_.drop_probability > 0.0) {
    std::bernoulli_distribution drop(opt_.drop_probability);
    buffer_.erase(
        std::remove_if(buffer_.begin(), buffer_.end(), [&](const Tagged&) { return drop(rng_); }),
        buffer_.end());
  }
  sortByTime(t0, t1);
  events->clear();
  events->reserve(buffer_.size());
  labels->clear();
  labels->reserve(buffer_.size());
  for (const Tagged& e : buffer_) {
    events->push_back(core::Event{e.t, e.x, e.y, e.p});
    labels->push_back(e.label);
  }
}

}  // namespace esvio::sim

namespace esvio::sim {

// simulator/events/time_sort.h says why this is std::stable_sort's order.
void NoiseInjector::sortByTime(double t0, double t1) {
  stableSortByTime(buffer_, t0, t1, sort_buffer_, sort_count_);
}

}  // namespace esvio::sim
