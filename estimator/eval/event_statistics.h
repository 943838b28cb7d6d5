#pragma once
// What an event stream says about its sensor's noise, measured the same way on real recordings
// and on simulated ones (esvio_noise_report), so that the simulator's noise presets can be
// checked against real sensors (issue 15). Streaming: events are added in batches in time order;
// memory is a few numbers per pixel and a fixed histogram, whatever the stream's length.
//
// Figures (finish()):
//  - events, sensor size, first / last stamp, span, mean rate per pixel, polarity balance;
//  - the per-pixel rate distribution (Hz, quantiles over every pixel, the silent ones included);
//  - hot pixels: a pixel with at least hot_min_events events, a rate of at least hot_min_rate_hz
//    and hot_factor x the highest rate among its 8 neighbours (an edge or a line crossing a pixel
//    often has a neighbour along it that fires about as often; a pixel that fires on its own has
//    none), with a count that a Poisson process at that neighbour's rate reaches with a
//    probability below hot_p_value (so the largest counts of a plain background do not pass);
//  - background activity: an event is isolated when none of its 8 neighbours fired within
//    support_window before or after it (the background-activity filter of Delbruck 2008, made
//    two-sided: a neighbour's latest event is un-counted when this one falls within its window;
//    earlier events of that neighbour are not revisited); the isolated rate is the isolated
//    events of the non-hot pixels per non-hot pixel per second, and the background rate b
//    corrects it for noise events that support each other: a Poisson background alone gives an
//    isolated rate of b exp(-16 b T) (T the window), inverted with Lambert's W. Signal events
//    that look isolated (sparse or slow edges) bias it up: on the desk scene at 240 x 180 with no
//    noise it reads ~1 Hz (simulator/README.md has the table against the labels);
//    Isolated events are not all noise (a lone signal event in a sparse scene is isolated too)
//    and noise events next to signal are not isolated, so it estimates the noise rate well where
//    signal is sparse; on simulated data the labels say how well (esvio_noise_report prints the
//    true rate beside it);
//  - same-pixel inter-event intervals (any polarity): a log histogram (20 bins per decade from
//    1 us to 100 s; quantiles are read from it, to 6 % of their value) and the share below 100 us;
//    the 1st percentile bounds the refractory period from above.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "estimator/core/events.h"

namespace esvio::eval {

struct EventStatisticsOptions {
  double support_window = 2e-3;  ///< [s] neighbour window of the isolation test (each side)
  double hot_factor = 2.5;       ///< x the highest rate of the 8 neighbours
  double hot_min_rate_hz = 5.0;  ///< and at least this rate
  uint32_t hot_min_events = 10;  ///< and at least this many events
  /// and a count that a Poisson process at the brightest neighbour's rate exceeds with at most
  /// this probability
  double hot_p_value = 1e-6;
  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

struct EventStatisticsReport {
  std::size_t events = 0;
  int width = 0, height = 0;
  double t_first = 0.0, t_last = 0.0, span = 0.0;  ///< [s]
  double rate_per_pixel_hz = 0.0;                  ///< events / (pixels span)
  double on_fraction = 0.0;                        ///< share of positive polarity
  double active_pixel_fraction = 0.0;              ///< pixels with at least one event
  double pixel_rate_p50_hz = 0.0, pixel_rate_p90_hz = 0.0, pixel_rate_p99_hz = 0.0,
         pixel_rate_max_hz = 0.0;
  std::size_t hot_pixels = 0;
  double hot_pixel_fraction = 0.0;
  double hot_pixel_rate_median_hz = 0.0;  ///< median rate of the hot pixels (0 if none)
  std::size_t hot_pixel_events = 0;
  double isolated_fraction = 0.0;     ///< isolated events / events (hot pixels included)
  double isolated_rate_hz = 0.0;      ///< isolated events of non-hot pixels per pixel per s
  double background_rate_hz = 0.0;    ///< the Poisson-corrected estimate (above)
  bool background_saturated = false;  ///< the isolated rate is past the correction's maximum
  /// ON share of those isolated events: shot noise is balanced, leakage is ON only, so a
  /// background of shot rate s and leak rate l gives (s / 2 + l) / (s + l).
  double isolated_on_fraction = 0.0;
  std::size_t intervals = 0;  ///< same-pixel intervals counted
  double interval_p1 = 0.0, interval_p10 = 0.0, interval_p50 = 0.0, interval_p90 = 0.0;  ///< [s]
  double interval_below_100us_fraction = 0.0;
  /// Histogram: counts of intervals in [edges[k], edges[k + 1]) (log-spaced; the first bin also
  /// takes shorter ones, the last longer ones).
  std::vector<double> interval_edges;
  std::vector<std::size_t> interval_counts;
};

class EventStatistics {
 public:
  /// Throws std::invalid_argument for a non-positive size or bad options.
  EventStatistics(int width, int height, const EventStatisticsOptions& options = {});
  /// Events in time order across calls (std::invalid_argument when a time goes back, or a pixel
  /// is outside the sensor).
  void add(const core::EventArray& events);
  /// The figures; the span is [first, last] event (a stream of one event has span 0 and zero
  /// rates).
  EventStatisticsReport finish() const;

 private:
  int width_, height_;
  EventStatisticsOptions opt_;
  std::vector<double> last_t_;  ///< per pixel, -inf before its first event
  std::vector<uint32_t> count_, isolated_;
  std::vector<uint8_t> last_isolated_;  ///< the pixel's latest event is counted isolated
  std::vector<uint8_t> last_on_;        ///< ... and is ON
  std::vector<uint32_t> isolated_on_;
  std::vector<std::size_t> hist_;
  std::size_t events_ = 0, on_ = 0;
  double t_first_ = 0.0, t_last_ = 0.0;
};

}  // namespace esvio::eval
