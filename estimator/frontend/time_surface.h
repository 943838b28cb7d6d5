#pragma once
// Time surface (paper eq. 1, after Lagorce et al. 2017 / ESVO): per pixel the time t_last(x) of its
// latest event; at a frame time t the 8-bit image
//     T(x, t) = 255 exp(-(t - t_last(x)) / eta)
// or, with the polarity-signed variant, 128 + 127 p_last(x) exp(-(t - t_last(x)) / eta).
//
// Speed: no std::exp per pixel per frame. exp() is replaced by a table indexed by the age
// quantised to eta / kLutPerEta; the table covers ages up to the point where the rounded value
// is 0 (255 e^-a < 0.5, a > eta ln 510 = 6.23 eta) and everything older is 0 (128 signed).
// With 1024 entries per eta the step of exp between two entries is < 255/1024 < 0.25 grey
// levels, so table and exact exp (both rounded) differ by at most 1 level.
#include <opencv2/core.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "estimator/core/events.h"

namespace esvio::frontend {

struct TimeSurfaceOptions {
  /// Decay constant [s] (paper's eta). 10 ms since 2026-12-24 (25 ms before): with the 4 ms
  /// latency stamp it lowers the temporal error on all 17 report datasets and the ATE on most
  /// of them (estimator/frontend/README.md, "A 10 ms decay").
  double eta = 0.010;
  bool polarity = false;       ///< signed variant 128 +- 127 T
  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

class TimeSurface {
 public:
  static constexpr int kLutPerEta = 1024;

  /// Throws std::invalid_argument naming the bad option or size.
  TimeSurface(int width, int height, const TimeSurfaceOptions& options = {});

  int width() const { return width_; }
  int height() const { return height_; }
  const TimeSurfaceOptions& options() const { return opt_; }

  /// Records the events (t in seconds). Events outside the sensor are counted and skipped.
  /// Events need not be sorted: a pixel keeps the latest time it has seen.
  void addEvents(const core::EventArray& events);
  /// Events [begin, end) of the array.
  void addEvents(const core::EventArray& events, std::size_t begin, std::size_t end);

  /// The CV_8UC1 image at time t, by table lookup. Pixels with t_last > t (events after the
  /// frame time) count as age 0.
  void render(double t, cv::Mat* image) const;
  cv::Mat render(double t) const {
    cv::Mat m;
    render(t, &m);
    return m;
  }
  /// The same image with std::exp per pixel (reference for tests).
  cv::Mat renderExact(double t) const;

  /// Latest event time at pixel (x, y); -inf when it never fired.
  double lastTime(int x, int y) const { return t_last_[static_cast<size_t>(y) * width_ + x]; }
  std::size_t eventsSkipped() const { return skipped_; }
  void reset();
  /// Software prefetch in addEvents (unsigned surface): the time of the event this many places
  /// ahead is requested while the current one is recorded (0 = off, the benchmark's baseline).
  /// The recorded times are the same for any distance.
  void setPrefetchDistance(int events);

 private:
  int width_, height_;
  TimeSurfaceOptions opt_;
  std::vector<double> t_last_;
  std::vector<int8_t> p_last_;
  std::vector<uint8_t> lut_;  ///< value of 255 exp(-a/eta) at a = (i + 0.5) eta / kLutPerEta
  double lut_scale_;          ///< entries per second of age
  std::size_t skipped_ = 0;
  int prefetch_ = 128;  // best of 0-512 on office s2 (street s3 agrees; bench_frontend_replay)
};

}  // namespace esvio::frontend
