#include "estimator/eval/event_statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace esvio::eval {

namespace {

constexpr int kBinsPerDecade = 20;
constexpr double kHistMin = 1e-6;  // [s]
constexpr int kDecades = 8;        // 1 us .. 100 s
constexpr int kBins = kBinsPerDecade * kDecades;

int binOf(double dt) {
  if (!(dt > kHistMin)) return 0;
  const int b = static_cast<int>(std::floor(std::log10(dt / kHistMin) * kBinsPerDecade));
  return std::clamp(b, 0, kBins - 1);
}
double edge(int k) { return kHistMin * std::pow(10.0, static_cast<double>(k) / kBinsPerDecade); }

// The q-quantile from the histogram: the geometric centre of the bin that holds it.
double histQuantile(const std::vector<std::size_t>& h, std::size_t total, double q) {
  if (total == 0) return 0.0;
  const double target = q * static_cast<double>(total);
  double acc = 0.0;
  for (int k = 0; k < kBins; ++k) {
    acc += static_cast<double>(h[k]);
    if (acc >= target) return std::sqrt(edge(k) * edge(k + 1));
  }
  return edge(kBins);
}

// P(N >= k) for N ~ Poisson(lambda), summed in log space from k up (k >= 1).
double poissonUpperTail(uint32_t k, double lambda) {
  double log_term = -lambda + k * std::log(lambda) - std::lgamma(k + 1.0);
  double sum = 0.0;
  for (uint32_t j = k; j < k + 100000; ++j) {
    const double term = std::exp(log_term);
    sum += term;
    if (term < 1e-18 * sum || (j > lambda && term < 1e-300)) break;
    log_term += std::log(lambda) - std::log(j + 1.0);
  }
  return std::min(sum, 1.0);
}

// Principal branch of Lambert's W on [-1/e, 0] (Halley's iteration; W0(-1/e) = -1).
double lambertW0(double x) {
  if (x <= -1.0 / M_E) return -1.0;
  double w = x < -0.25 ? -1.0 + std::sqrt(2.0 * (1.0 + M_E * x)) : x;  // series near -1/e, or x
  for (int k = 0; k < 50; ++k) {
    const double e = std::exp(w), f = w * e - x;
    const double step = f / (e * (w + 1.0) - (w + 2.0) * f / (2.0 * w + 2.0));
    w -= step;
    if (std::abs(step) < 1e-14 * (1.0 + std::abs(w))) break;
  }
  return w;
}

double sortedQuantile(const std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t i =
      std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  return v[i];
}

}  // namespace

std::string EventStatisticsOptions::validate() const {
  if (!(support_window > 0.0 && std::isfinite(support_window)))
    return "support_window: must be > 0";
  if (!(hot_factor >= 1.0 && std::isfinite(hot_factor))) return "hot_factor: must be >= 1";
  if (!(hot_min_rate_hz >= 0.0 && std::isfinite(hot_min_rate_hz)))
    return "hot_min_rate_hz: must be >= 0";
  if (hot_min_events < 1) return "hot_min_events: must be >= 1";
  if (!(hot_p_value > 0.0 && hot_p_value < 1.0)) return "hot_p_value: must be in (0, 1)";
  return {};
}

EventStatistics::EventStatistics(int width, int height, const EventStatisticsOptions& options)
    : width_(width), height_(height), opt_(options) {
  if (width <= 0 || height <= 0 || static_cast<int64_t>(width) * height > (int64_t{1} << 26))
    throw std::invalid_argument(
        "EventStatistics: sensor size must be positive (and <= 2^26 pixels)");
  if (const std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("EventStatisticsOptions." + e);
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  last_t_.assign(n, -std::numeric_limits<double>::infinity());
  count_.assign(n, 0);
  isolated_.assign(n, 0);
  last_isolated_.assign(n, 0);
  last_on_.assign(n, 0);
  isolated_on_.assign(n, 0);
  hist_.assign(kBins, 0);
}

void EventStatistics::add(const core::EventArray& ev) {
  const double win = opt_.support_window;
  for (std::size_t k = 0; k < ev.size(); ++k) {
    const double t = ev.t[k];
    const int x = ev.x[k], y = ev.y[k];
    if (x >= width_ || y >= height_)
      throw std::invalid_argument("EventStatistics: pixel (" + std::to_string(x) + ", " +
                                  std::to_string(y) + ") outside the " + std::to_string(width_) +
                                  "x" + std::to_string(height_) + " sensor");
    if (events_ > 0 && t < t_last_) throw std::invalid_argument("EventStatistics: time goes back");
    if (events_ == 0) t_first_ = t;
    t_last_ = t;
    ++events_;
    if (ev.p[k] > 0) ++on_;
    const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
    // Support from the past (a neighbour fired within the window before) and, for the
    // neighbours' latest events, from the future: this event supports each of them that is
    // within the window and was counted isolated.
    bool supported = false;
    for (int dy = -1; dy <= 1; ++dy) {
      const int yy = y + dy;
      if (yy < 0 || yy >= height_) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = x + dx;
        if ((dx == 0 && dy == 0) || xx < 0 || xx >= width_) continue;
        const std::size_t j = static_cast<std::size_t>(yy) * width_ + xx;
        if (t - last_t_[j] <= win) {
          supported = true;
          if (last_isolated_[j]) {
            --isolated_[j];
            if (last_on_[j]) --isolated_on_[j];
            last_isolated_[j] = 0;
          }
        }
      }
    }
    const bool on = ev.p[k] > 0;
    if (!supported) {
      ++isolated_[i];
      if (on) ++isolated_on_[i];
    }
    last_isolated_[i] = supported ? 0 : 1;
    last_on_[i] = on ? 1 : 0;
    if (count_[i] > 0) ++hist_[binOf(t - last_t_[i])];
    ++count_[i];
    last_t_[i] = t;
  }
}

EventStatisticsReport EventStatistics::finish() const {
  EventStatisticsReport r;
  r.events = events_;
  r.width = width_;
  r.height = height_;
  r.t_first = t_first_;
  r.t_last = t_last_;
  r.span = events_ > 0 ? t_last_ - t_first_ : 0.0;
  const std::size_t n = count_.size();
  r.on_fraction = events_ > 0 ? static_cast<double>(on_) / static_cast<double>(events_) : 0.0;
  const double span = r.span > 0.0 ? r.span : std::numeric_limits<double>::infinity();
  r.rate_per_pixel_hz = static_cast<double>(events_) / (static_cast<double>(n) * span);
  std::vector<double> rates(n);
  std::size_t active = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rates[i] = count_[i] / span;
    if (count_[i] > 0) ++active;
  }
  r.active_pixel_fraction = static_cast<double>(active) / static_cast<double>(n);
  std::vector<double> sorted = rates;
  std::sort(sorted.begin(), sorted.end());
  r.pixel_rate_p50_hz = sortedQuantile(sorted, 0.5);
  r.pixel_rate_p90_hz = sortedQuantile(sorted, 0.9);
  r.pixel_rate_p99_hz = sortedQuantile(sorted, 0.99);
  r.pixel_rate_max_hz = sorted.empty() ? 0.0 : sorted.back();

  // Hot: a pixel far above every one of its 8 neighbours (an edge or a line has a neighbour
  // along it that fires about as often; a pixel that fires on its own has none).
  std::vector<double> hot_rates;
  std::size_t isolated_all = 0, isolated_cold = 0, isolated_cold_on = 0;
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
      isolated_all += isolated_[i];
      bool hot = false;
      if (count_[i] >= opt_.hot_min_events && rates[i] >= opt_.hot_min_rate_hz) {
        double neighbour_max = 0.0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= width_ || yy >= height_) continue;
            neighbour_max =
                std::max(neighbour_max, rates[static_cast<std::size_t>(yy) * width_ + xx]);
          }
        // ... and a count its brightest neighbour's rate makes implausible (a Poisson tail):
        // in a background of a few events per pixel the largest counts would pass the ratio.
        const double lambda = std::max(neighbour_max * span, 1.0);
        hot = rates[i] >= opt_.hot_factor * neighbour_max &&
              poissonUpperTail(count_[i], lambda) < opt_.hot_p_value;
      }
      if (hot) {
        hot_rates.push_back(rates[i]);
        r.hot_pixel_events += count_[i];
      } else {
        isolated_cold += isolated_[i];
        isolated_cold_on += isolated_on_[i];
      }
    }
  }
  r.hot_pixels = hot_rates.size();
  r.hot_pixel_fraction = static_cast<double>(r.hot_pixels) / static_cast<double>(n);
  std::sort(hot_rates.begin(), hot_rates.end());
  r.hot_pixel_rate_median_hz = hot_rates.empty() ? 0.0 : hot_rates[hot_rates.size() / 2];
  r.isolated_fraction =
      events_ > 0 ? static_cast<double>(isolated_all) / static_cast<double>(events_) : 0.0;
  r.isolated_rate_hz = n > r.hot_pixels ? static_cast<double>(isolated_cold) /
                                              (static_cast<double>(n - r.hot_pixels) * span)
                                        : 0.0;
  // Poisson correction: background events of rate b per pixel are isolated with probability
  // exp(-8 b 2T) (no event in 8 neighbours over the 2T window), so the isolated rate is
  // m = b exp(-16 b T); its smaller root is b = -W0(-16 T m) / (16 T). Beyond the maximum of
  // b exp(-16 b T), 1 / (16 e T), the estimate saturates at b = 1 / (16 T).
  const double a = 16.0 * opt_.support_window;
  r.background_rate_hz = -lambertW0(-a * r.isolated_rate_hz) / a;
  r.background_saturated = a * r.isolated_rate_hz >= 1.0 / M_E;
  r.isolated_on_fraction =
      isolated_cold > 0 ? static_cast<double>(isolated_cold_on) / static_cast<double>(isolated_cold)
                        : 0.0;

  std::size_t total = 0;
  for (std::size_t c : hist_) total += c;
  r.intervals = total;
  r.interval_p1 = histQuantile(hist_, total, 0.01);
  r.interval_p10 = histQuantile(hist_, total, 0.10);
  r.interval_p50 = histQuantile(hist_, total, 0.50);
  r.interval_p90 = histQuantile(hist_, total, 0.90);
  std::size_t below = 0;
  for (int k = 0; k < kBins && edge(k + 1) <= 100e-6 * (1 + 1e-9); ++k) below += hist_[k];
  r.interval_below_100us_fraction =
      total > 0 ? static_cast<double>(below) / static_cast<double>(total) : 0.0;
  for (int k = 0; k <= kBins; ++k) r.interval_edges.push_back(edge(k));
  r.interval_counts = hist_;
  return r;
}

}  // namespace esvio::eval
