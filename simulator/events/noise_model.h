#pragma once
// Sensor noise that does not come from the scene, injected into the signal events of one camera,
// with a label per event (event_label.h). Rates are per pixel, in Hz, so they do not depend on the
// resolution or on the render rate.
#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "simulator/events/event_label.h"

namespace esvio::sim {

struct NoiseOptions {
  /// Background activity (shot noise), both polarities equally likely [Hz per pixel].
  double shot_rate_hz = 0.0;
  /// Shot noise grows in the dark: rate(I) = shot_rate_hz * (1 + shot_dark_gain * (1 - I)),
  /// I in [0, 1]. 0 = uniform.
  double shot_dark_gain = 0.0;
  /// Junction-leakage ON events [Hz per pixel].
  double leak_rate_hz = 0.0;
  /// Fraction of pixels that are hot, and the rate at which each fires [Hz], both polarities.
  double hot_pixel_fraction = 0.0;
  double hot_pixel_rate_hz = 0.0;
  /// Gaussian timestamp jitter of every event [s]; jittered times are kept inside the interval
  /// being processed so the stream stays sorted across intervals.
  double timestamp_jitter = 0.0;
  /// Probability that any event is lost (bus saturation, arbiter drops).
  double drop_probability = 0.0;
  uint64_t seed = 2;

  std::string validate() const;
};

/// Named presets. What they imitate (rates from v2e (Hu et al. 2021), DVS-Voltmeter (Lin et al.
/// 2022) and sensor data sheets):
///  "clean"   : no noise at all (ideal sensor).
///  "default" : a VGA sensor indoors in good light: ~0.2 Hz/px background, a few hot pixels at
///              50 Hz, 50 us jitter (not fitted to a recording: "prophesee_gen3" is).
///  "noisy"   : a DAVIS240/346 in dim indoor light: ~1 Hz/px background rising in the dark,
///              more leak, 0.2 ms jitter, 1 % drops.
///  "extreme" : low light / high gain: ~5 Hz/px background, many hot pixels, 1 ms jitter, 5 %
///  drops. "prophesee_gen3", "dvxplorer": background (shot / leak split), hot-pixel fraction and
///  rate
///              measured on the real recordings of ../shared/data/events by esvio_noise_report
///              (simulator/README.md): 0.09 Hz/px mostly ON leak, 5e-5 hot pixels at 3 kHz; 1.25
///              Hz/px balanced, 1.3e-3 hot pixels at 75 Hz.
/// The per-pixel non-idealities (threshold mismatch, refractory period, bandwidth) of each preset
/// are returned by eventGeneratorPreset() in the same way. Returns false for an unknown name.
bool noisePreset(const std::string& name, NoiseOptions* out);
/// The preset names, comma-separated in the order above ("clean, default, ..."), for messages.
std::string noisePresetList();

/// Per-camera noise source. Deterministic: the same seed and inputs give the same events.
class NoiseInjector {
 public:
  NoiseInjector(int width, int height, const NoiseOptions& options);

  /// Merges noise for the interval (t0, t1] into `events` (signal events of that interval, sorted),
  /// applies jitter and drops to all of them, and writes one label per resulting event.
  /// `intensity` (CV_32FC1, may be empty) drives the dark-dependent shot rate.
  /// `input_labels` (one per incoming event, or null = all kSignal) are the labels the incoming
  /// events keep, for noise added to events that already carry noise (PostNoise); the random
  /// draws do not depend on it.
  void apply(double t0, double t1, const cv::Mat& intensity, core::EventArray* events,
             std::vector<uint8_t>* labels, const std::vector<uint8_t>* input_labels = nullptr);

  const std::vector<uint32_t>& hotPixels() const { return hot_pixels_; }

 private:
  void addEvent(double t, uint32_t pixel, int8_t p, EventLabel label);

  int width_, height_;
  NoiseOptions opt_;
  std::mt19937_64 rng_;
  std::vector<uint32_t> hot_pixels_;

  struct Tagged {
    double t;
    uint16_t x, y;
    int8_t p;
    uint8_t label;
  };
  std::vector<Tagged> buffer_;
  std::vector<Tagged> sort_buffer_;   ///< scratch of sortByTime()
  std::vector<uint32_t> sort_count_;  ///< scratch of sortByTime()

  /// buffer_ sorted by time, ties in their order: exactly std::stable_sort's result, in O(n).
  void sortByTime(double t0, double t1);
};

}  // namespace esvio::sim
