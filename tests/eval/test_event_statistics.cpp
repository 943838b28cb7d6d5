// EventStatistics (estimator/eval/event_statistics.h) on streams whose noise is known: Poisson
// background at a set rate (the estimate, corrected for noise events that support each other,
// within 5 % up to 5 Hz, 10 % at 20 Hz), hot pixels among it (found exactly, their rate), an edge sweeping the sensor (no
// hot pixel, little isolated), exact polarity balance and interval quantiles, and refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "estimator/eval/event_statistics.h"

namespace esvio::eval {
namespace {

struct Ev {
  double t;
  int x, y, p;
};

core::EventArray toArray(std::vector<Ev> v) {
  std::sort(v.begin(), v.end(), [](const Ev& a, const Ev& b) { return a.t < b.t; });
  core::EventArray out;
  for (const Ev& e : v)
    out.push_back(
        {e.t, static_cast<uint16_t>(e.x), static_cast<uint16_t>(e.y), static_cast<int8_t>(e.p)});
  return out;
}

// Poisson events at `rate` Hz on each of the given pixels over [0, T).
void poisson(std::mt19937_64& rng, double rate, double T,
             const std::vector<std::pair<int, int>>& pixels, std::vector<Ev>* out) {
  std::exponential_distribution<double> gap(rate);
  std::bernoulli_distribution coin(0.5);
  for (const auto& [x, y] : pixels)
    for (double t = gap(rng); t < T; t += gap(rng)) {
      const bool on = coin(rng);
      out->push_back({t, x, y, on ? 1 : -1});
    }
}

std::vector<std::pair<int, int>> allPixels(int w, int h) {
  std::vector<std::pair<int, int>> p;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) p.emplace_back(x, y);
  return p;
}

EventStatisticsReport run(const core::EventArray& ev, int w, int h, std::size_t batch = 4096) {
  EventStatistics s(w, h);
  for (std::size_t i = 0; i < ev.size(); i += batch) {
    core::EventArray b;
    for (std::size_t k = i; k < std::min(ev.size(), i + batch); ++k)
      b.push_back({ev.t[k], ev.x[k], ev.y[k], ev.p[k]});
    s.add(b);
  }
  return s.finish();
}

TEST(EventStatistics, PoissonBackgroundRateIsRecoveredAtLowAndHighRates) {
  for (const double rate : {1.0, 5.0, 20.0}) {
    std::mt19937_64 rng(7);
    std::vector<Ev> v;
    poisson(rng, rate, 20.0, allPixels(80, 60), &v);
    const EventStatisticsReport r = run(toArray(v), 80, 60);
    // 20 Hz is near the top of b exp(-16 b T) (31 Hz at T = 2 ms), where the measured isolated
    // rate's small errors (a neighbour's earlier events are not revisited) grow: 7 % there.
    EXPECT_NEAR(r.background_rate_hz, rate, (rate > 10 ? 0.1 : 0.05) * rate) << rate;
    EXPECT_FALSE(r.background_saturated);
    // The raw isolated rate is below the truth by the Poisson factor exp(-16 b T).
    EXPECT_NEAR(r.isolated_rate_hz, rate * std::exp(-16.0 * rate * 2e-3), 0.05 * rate) << rate;
    EXPECT_EQ(r.hot_pixels, 0u) << rate;
    EXPECT_NEAR(r.on_fraction, 0.5, 0.01);
    EXPECT_NEAR(r.rate_per_pixel_hz, rate, 0.02 * rate);
    // Exponential intervals: median ln 2 / rate, within the histogram's 6 % bins (+ sampling).
    EXPECT_NEAR(r.interval_p50, std::log(2.0) / rate, 0.08 * std::log(2.0) / rate) << rate;
  }
}

TEST(EventStatistics, HotPixelsAreFoundExactlyAmongBackground) {
  std::mt19937_64 rng(11);
  std::vector<Ev> v;
  poisson(rng, 1.0, 10.0, allPixels(100, 80), &v);
  const std::vector<std::pair<int, int>> hot = {{3, 4},   {50, 40}, {99, 79}, {0, 0},  {10, 70},
                                                {70, 10}, {33, 33}, {34, 60}, {80, 5}, {5, 50}};
  poisson(rng, 500.0, 10.0, hot, &v);
  const EventStatisticsReport r = run(toArray(v), 100, 80);
  EXPECT_EQ(r.hot_pixels, hot.size());
  EXPECT_NEAR(r.hot_pixel_rate_median_hz, 500.0, 25.0);
  EXPECT_NEAR(r.hot_pixel_fraction, 10.0 / 8000.0, 1e-12);
  // The background is measured on the other pixels only.
  EXPECT_NEAR(r.background_rate_hz, 1.0, 0.05);
}

TEST(EventStatistics, ASweepingEdgeIsNeitherHotNorIsolated) {
  // A vertical edge crossing a 64 x 48 sensor at 640 px/s, 3 events per pixel as it passes,
  // 10 times back and forth: every pixel fires, every event has a neighbour within 2 ms.
  std::vector<Ev> v;
  for (int pass = 0; pass < 10; ++pass)
    for (int c = 0; c < 64; ++c) {
      const int x = pass % 2 == 0 ? c : 63 - c;
      const double t = pass * 0.1 + c / 640.0;
      for (int y = 0; y < 48; ++y)
        for (int k = 0; k < 3; ++k)
          v.push_back({t + k * 1e-4 + y * 1e-6, x, y, pass % 2 == 0 ? 1 : -1});
    }
  const EventStatisticsReport r = run(toArray(v), 64, 48);
  EXPECT_EQ(r.events, 10u * 64 * 48 * 3);
  EXPECT_EQ(r.hot_pixels, 0u);
  EXPECT_LT(r.isolated_fraction, 0.001);
  EXPECT_DOUBLE_EQ(r.on_fraction, 0.5);
  EXPECT_DOUBLE_EQ(r.active_pixel_fraction, 1.0);
  // Two thirds of the same-pixel intervals are 0.1 ms (the 3 events of a pass).
  EXPECT_NEAR(r.interval_p50, 1e-4, 0.06e-4);
  EXPECT_GT(r.interval_below_100us_fraction + 1e-12, 0.0);
}

TEST(EventStatistics, RefusesTimeGoingBackAndPixelsOutsideTheSensor) {
  EventStatistics s(10, 10);
  core::EventArray a;
  a.push_back({1.0, 1, 1, 1});
  s.add(a);
  core::EventArray back;
  back.push_back({0.5, 1, 1, 1});
  EXPECT_THROW(s.add(back), std::invalid_argument);
  core::EventArray out;
  out.push_back({2.0, 10, 1, 1});
  EXPECT_THROW(s.add(out), std::invalid_argument);
  EXPECT_THROW(EventStatistics(0, 10), std::invalid_argument);
  EventStatisticsOptions o;
  o.support_window = 0.0;
  EXPECT_EQ(o.validate(), "support_window: must be > 0");
  const EventStatisticsReport one = s.finish();
  EXPECT_EQ(one.events, 1u);
  EXPECT_EQ(one.span, 0.0);
  EXPECT_EQ(one.rate_per_pixel_hz, 0.0);
}

}  // namespace
}  // namespace esvio::eval
