#include "estimator/frontend/time_surface.h"

#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <limits>
#include <stdexcept>

namespace esvio::frontend {

std::string TimeSurfaceOptions::validate() const {
  // Above 10 s every pixel that ever fired stays bright: no longer a time surface.
  if (!(std::isfinite(eta) && eta > 0.0 && eta <= 10.0)) return "eta: must be in (0, 10] s";
  return "";
}

TimeSurface::TimeSurface(int width, int height, const TimeSurfaceOptions& options)
    : width_(width), height_(height), opt_(options) {
  if (const std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("TimeSurfaceOptions." + e);
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536)
    throw std::invalid_argument("TimeSurface: size must be in 1..65536, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  t_last_.assign(static_cast<size_t>(width) * height, -std::numeric_limits<double>::infinity());
  p_last_.assign(t_last_.size(), 0);
  // Table up to the age where 255 e^-a rounds to 0, i.e. a > ln(510) eta.
  const int n = static_cast<int>(std::ceil(std::log(510.0) * kLutPerEta)) + 1;
  lut_.resize(n + 1);  // + a sentinel 0 for ages >= n (render's vector path clamps to n)
  for (int i = 0; i < n; ++i)
    lut_[i] = static_cast<uint8_t>(std::lround(255.0 * std::exp(-(i + 0.5) / kLutPerEta)));
  lut_[n] = 0;
  lut_scale_ = kLutPerEta / opt_.eta;
}

void TimeSurface::setPrefetchDistance(int events) {
  if (events < 0 || events > 4096)
    throw std::invalid_argument("TimeSurface::setPrefetchDistance: 0..4096 events, got " +
                                std::to_string(events));
  prefetch_ = events;
}

void TimeSurface::reset() {
  std::fill(t_last_.begin(), t_last_.end(), -std::numeric_limits<double>::infinity());
  std::fill(p_last_.begin(), p_last_.end(), 0);
  skipped_ = 0;
}

void TimeSurface::addEvents(const core::EventArray& events) {
  addEvents(events, 0, events.size());
}

void TimeSurface::addEvents(const core::EventArray& ev, std::size_t begin, std::size_t end) {
  // The unsigned surface never reads the polarity: not storing it saves a second random
  // memory access per event (the time and polarity arrays are 2.4 MB and 0.3 MB at VGA, far
  // from cache for events that land anywhere on the sensor).
  if (!opt_.polarity) {
    // Each event's pixel is a cache miss once the tracker and the filter have run since the
    // previous frame, and the misses are independent: asking for the line of the event
    // prefetch_ places ahead keeps several in flight (bench_frontend_replay, cache-cold).
    const std::size_t D = static_cast<std::size_t>(prefetch_);
    const unsigned W = static_cast<unsigned>(width_), H = static_cast<unsigned>(height_);
    for (std::size_t k = begin; k < end; ++k) {
      if (D > 0 && k + D < end) {
        const unsigned px = ev.x[k + D], py = ev.y[k + D];
        if (px < W && py < H) __builtin_prefetch(&t_last_[static_cast<size_t>(py) * W + px], 1);
      }
      const int x = ev.x[k], y = ev.y[k];
      if (x >= width_ || y >= height_) {
        ++skipped_;
        continue;
      }
      double& tl = t_last_[static_cast<size_t>(y) * width_ + x];
      if (ev.t[k] >= tl) tl = ev.t[k];
    }
    return;
  }
  for (std::size_t k = begin; k < end; ++k) {
    const int x = ev.x[k], y = ev.y[k];
    if (x >= width_ || y >= height_) {
      ++skipped_;
      continue;
    }
    const size_t i = static_cast<size_t>(y) * width_ + x;
    if (ev.t[k] >= t_last_[i]) {
      t_last_[i] = ev.t[k];
      p_last_[i] = ev.p[k];
    }
  }
}

void TimeSurface::render(double t, cv::Mat* image) const {
  image->create(height_, width_, CV_8UC1);
  const int n = static_cast<int>(lut_.size()) - 1;  // entries before the sentinel
  const uint8_t* lut = lut_.data();
  // Age in table entries: idx = (t - t_last) * scale; t_last = -inf gives +inf, > n.
  for (int y = 0; y < height_; ++y) {
    uint8_t* row = image->ptr<uint8_t>(y);
    const double* tl = t_last_.data() + static_cast<size_t>(y) * width_;
    if (!opt_.polarity) {
      int x = 0;
#if defined(__SSE2__)
      // Two ages per register: clamped to [0, n] in double (so +inf and ages past the table
      // become n, the sentinel 0) before the truncating conversion, which then equals the
      // scalar loop's static_cast<int> on every pixel.
      const __m128d vt = _mm_set1_pd(t), vs = _mm_set1_pd(lut_scale_), vzero = _mm_setzero_pd(),
                    vn = _mm_set1_pd(static_cast<double>(n));
      alignas(16) int32_t idx[4];
      for (; x + 4 <= width_; x += 4) {
        const __m128d a0 = _mm_mul_pd(_mm_sub_pd(vt, _mm_loadu_pd(tl + x)), vs);
        const __m128d a1 = _mm_mul_pd(_mm_sub_pd(vt, _mm_loadu_pd(tl + x + 2)), vs);
        const __m128i i0 = _mm_cvttpd_epi32(_mm_min_pd(_mm_max_pd(a0, vzero), vn));
        const __m128i i1 = _mm_cvttpd_epi32(_mm_min_pd(_mm_max_pd(a1, vzero), vn));
        _mm_store_si128(reinterpret_cast<__m128i*>(idx), _mm_unpacklo_epi64(i0, i1));
        row[x] = lut[idx[0]];
        row[x + 1] = lut[idx[1]];
        row[x + 2] = lut[idx[2]];
        row[x + 3] = lut[idx[3]];
      }
#endif
      for (; x < width_; ++x) {
        const double a = (t - tl[x]) * lut_scale_;
        row[x] = a < n ? lut[a > 0.0 ? static_cast<int>(a) : 0] : 0;
      }
    } else {
      const int8_t* pl = p_last_.data() + static_cast<size_t>(y) * width_;
      for (int x = 0; x < width_; ++x) {
        const double a = (t - tl[x]) * lut_scale_;
        const int v = a < n ? lut[a > 0.0 ? static_cast<int>(a) : 0] : 0;
        // 128 +- 127 T with T = v / 255, rounded; a pixel without events is 128.
        const int s = (127 * v + 127) / 255;
        row[x] = static_cast<uint8_t>(pl[x] > 0 ? 128 + s : 128 - s);
      }
    }
  }
}

cv::Mat TimeSurface::renderExact(double t) const {
  cv::Mat m(height_, width_, CV_8UC1);
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      const size_t i = static_cast<size_t>(y) * width_ + x;
      const double T = std::exp(-std::max(0.0, t - t_last_[i]) / opt_.eta);
      m.at<uint8_t>(y, x) =
          opt_.polarity ? static_cast<uint8_t>(std::lround(128.0 + (p_last_[i] > 0 ? 127.0 : -127.0) * T))
                        : static_cast<uint8_t>(std::lround(255.0 * T));
    }
  return m;
}

}  // namespace esvio::frontend
