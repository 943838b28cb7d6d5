#include "simulator/events/event_generator.h"

#include "simulator/events/band_scan.h"
#include "simulator/events/time_sort.h"

#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
// An AVX2 path for warpBounds, chosen at run time (GCC / Clang on x86-64).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define ESVIO_WARP_AVX2 1
#include <immintrin.h>
#else
#define ESVIO_WARP_AVX2 0
#endif
#include <atomic>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace esvio::sim {

namespace detail {
namespace {
std::atomic<bool>& avx2Switch() {
#if ESVIO_WARP_AVX2
  static std::atomic<bool> on{__builtin_cpu_supports("avx2") != 0};
#else
  static std::atomic<bool> on{false};
#endif
  return on;
}
}  // namespace
bool warpAvx2() { return avx2Switch().load(std::memory_order_relaxed); }
namespace {
std::atomic<bool> window_skip{true};
}
bool warpWindowSkip() { return window_skip.load(std::memory_order_relaxed); }
void setWarpWindowSkip(bool on) { window_skip.store(on); }
bool setWarpAvx2(bool on) {
#if ESVIO_WARP_AVX2
  if (on && !__builtin_cpu_supports("avx2")) return false;
#else
  if (on) return false;
#endif
  avx2Switch().store(on);
  return true;
}
}  // namespace detail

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
  ranges_of_ = pixel_ranges_of_ = nullptr;
  L_.create(height_, width_, CV_64FC1);
  const float* I = intensity.ptr<float>();
  double* L = L_.ptr<double>();
  for (int i = 0; i < width_ * height_; ++i) L[i] = std::log(opt_.log_eps + std::max(0.0f, I[i]));
  L_ref_ = L_.clone();
  std::fill(t_last_event_.begin(), t_last_event_.end(), -1e300);
  t_ = t;
  initialized_ = true;
}

void EventGenerator::crossings(int i, double L0, double L1, double t0, double dt,
                               std::vector<Pending>& pending) {
  if (L1 == L0) return;
  double& ref = L_ref_.ptr<double>()[i];
  // Cheap reject first: most pixels stay inside their threshold band.
  if (L1 < ref + cur_pos_.ptr<double>()[i] && L1 > ref - cur_neg_.ptr<double>()[i]) return;
  double& cp = cur_pos_.ptr<double>()[i];
  double& cn = cur_neg_.ptr<double>()[i];
  const double inv_slope = dt / (L1 - L0);
  // Walk the crossings in time order; only one direction is possible within a linear interval.
  const bool up = L1 > L0;
  while (true) {
    const double level = up ? ref + cp : ref - cn;
    if (up ? level > L1 : level < L1) break;
    const double te = t0 + (level - L0) * inv_slope;
    if (te - t_last_event_[i] >= opt_.refractory_period) {
      pending.push_back({te, static_cast<uint32_t>(i), static_cast<int8_t>(up ? 1 : -1)});
      t_last_event_[i] = te;
    }
    // The reference follows the crossing even inside the refractory period (the event is lost,
    // the pixel is not blind to the change afterwards).
    ref = level;
    if (up)
      cp = drawThreshold(C_pos_.ptr<double>()[i]);
    else
      cn = drawThreshold(C_neg_.ptr<double>()[i]);
  }
}

void EventGenerator::step(const cv::Mat& intensity, double t, core::EventArray* out) {
  checkImage(intensity);
  if (!initialized_) throw std::logic_error("EventGenerator::step before reset");
  if (!(t > t_)) throw std::invalid_argument("EventGenerator: time must increase");
  const double t0 = t_, dt = t - t_;
  const float* I = intensity.ptr<float>();
  double* L = L_.ptr<double>();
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
    crossings(i, L0, L1, t0, dt, pending_);
  }
  emitPending(t, out);
  t_ = t;
}

void EventGenerator::emitPending(double t_end, core::EventArray* out) {
  // Pixels were visited in index order, so a stable sort by time gives ties by pixel index
  // (linear-time, std::stable_sort's order: time_sort.h).
  stableSortByTime(pending_, t_, t_end, sort_scratch_, sort_count_);
  out->reserve(out->size() + pending_.size());
  for (const Pending& e : pending_) {
    out->push_back(core::Event{e.t, static_cast<uint16_t>(e.pixel % width_),
                               static_cast<uint16_t>(e.pixel / width_), e.p});
  }
}

void EventGenerator::logImage(const cv::Mat& intensity, double log_eps, cv::Mat* L) {
  // In place in *L (reused by the caller from call to call; never the input).
  if (L->data != nullptr && L->data == intensity.data)
    throw std::invalid_argument("EventGenerator::logImage: output aliases the input");
  cv::max(intensity, 0.0, *L);
  *L += log_eps;
  cv::log(*L, *L);
}

namespace {
// Catmull-Rom weights of the four taps around a sample at fraction f in [0, 1) past tap 1. A
// cubic keeps an edge's profile under a sub-pixel shift, where a bilinear lookup at half a pixel
// averages two pixels (a second box blur: edges crossed by the warp fire too early / too late by
// up to half the time the edge takes to cross a pixel).
inline void catmullRom(float f, float* w) {
  const float f2 = f * f, f3 = f2 * f;
  w[0] = 0.5f * (-f3 + 2 * f2 - f);
  w[1] = 0.5f * (3 * f3 - 5 * f2 + 2);
  w[2] = 0.5f * (-3 * f3 + 4 * f2 + f);
  w[3] = 0.5f * (f3 - f2);
}

// Bicubic (Catmull-Rom) lookup with clamping to the image (replicated border); exact at pixel
// centres.
inline float bicubic(const float* img, int w, int h, float x, float y) {
  x = std::clamp(x, 0.0f, static_cast<float>(w - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(h - 1));
  const int xi = static_cast<int>(x), yi = static_cast<int>(y);
  float wx[4], wy[4];
  catmullRom(x - xi, wx);
  catmullRom(y - yi, wy);
#if defined(__SSE2__)
  // Away from the borders (no tap clamped): the four rows loaded whole and transposed, so each
  // lane sums one row's taps in the scalar order below; the rows' weighted sums are then added
  // one by one from 0, as below: the same value bit for bit.
  if (xi >= 1 && xi + 2 < w && yi >= 1 && yi + 2 < h) {
    const float* r0 = img + static_cast<size_t>(yi - 1) * w + (xi - 1);
    __m128 c0 = _mm_loadu_ps(r0), c1 = _mm_loadu_ps(r0 + w), c2 = _mm_loadu_ps(r0 + 2 * w),
           c3 = _mm_loadu_ps(r0 + 3 * w);
    _MM_TRANSPOSE4_PS(c0, c1, c2, c3);  // c_k: tap k of rows 0 .. 3
    const __m128 t = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(wx[0]), c0),
                                                      _mm_mul_ps(_mm_set1_ps(wx[1]), c1)),
                                           _mm_mul_ps(_mm_set1_ps(wx[2]), c2)),
                                _mm_mul_ps(_mm_set1_ps(wx[3]), c3));
    alignas(16) float m[4];
    _mm_store_ps(m, _mm_mul_ps(_mm_loadu_ps(wy), t));
    float sum = 0.0f;
    for (int j = 0; j < 4; ++j) sum += m[j];
    const float* r1 = r0 + w + 1;
    const float* r2 = r1 + w;
    const float lo = std::min(std::min(r1[0], r1[1]), std::min(r2[0], r2[1]));
    const float hi = std::max(std::max(r1[0], r1[1]), std::max(r2[0], r2[1]));
    return std::clamp(sum, lo, hi);
  }
#endif
  int cx[4], cy[4];
  for (int k = 0; k < 4; ++k) {
    cx[k] = std::clamp(xi - 1 + k, 0, w - 1);
    cy[k] = std::clamp(yi - 1 + k, 0, h - 1);
  }
  float sum = 0.0f;
  for (int j = 0; j < 4; ++j) {
    const float* r = img + static_cast<size_t>(cy[j]) * w;
    sum += wy[j] * (wx[0] * r[cx[0]] + wx[1] * r[cx[1]] + wx[2] * r[cx[2]] + wx[3] * r[cx[3]]);
  }
  // Anti-ringing: the cubic overshoots a step by up to ~7 % of its height, which at a sharp
  // high-contrast edge (a log step of 2) is most of a threshold and would fire spurious events.
  // Clamp to the range of the four nearest pixels (the bilinear footprint).
  const float* r1 = img + static_cast<size_t>(cy[1]) * w;
  const float* r2 = img + static_cast<size_t>(cy[2]) * w;
  const float lo = std::min(std::min(r1[cx[1]], r1[cx[2]]), std::min(r2[cx[1]], r2[cx[2]]));
  const float hi = std::max(std::max(r1[cx[1]], r1[cx[2]]), std::max(r2[cx[1]], r2[cx[2]]));
  return std::clamp(sum, lo, hi);
}

// The 2 x 2 ranges bicubic() clamps its values to, interleaved (CV_32FC2: lo, hi): lo(j, i) /
// hi(j, i) = min / max of the pixels (i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1), the ones
// beyond the last column or row replaced by it, as bicubic() clamps its taps. Interleaved because
// warpBounds reads both of a position with one 8-byte load.
void blockRanges(const cv::Mat& img, cv::Mat* lohi, std::vector<float>* rows) {
  const int w = img.cols, h = img.rows;
  lohi->create(h, w, CV_32FC2);
  rows->resize(2 * static_cast<size_t>(w));
  float* rmin = rows->data();
  float* rmax = rmin + w;
  for (int j = 0; j < h; ++j) {
    const float* r1 = img.ptr<float>(j);
    const float* r2 = img.ptr<float>(std::min(j + 1, h - 1));
    for (int i = 0; i < w; ++i) {
      rmin[i] = std::min(r1[i], r2[i]);
      rmax[i] = std::max(r1[i], r2[i]);
    }
    float* o = lohi->ptr<float>(j);
    for (int i = 0; i + 1 < w; ++i) {
      o[2 * i] = std::min(rmin[i], rmin[i + 1]);
      o[2 * i + 1] = std::max(rmax[i], rmax[i + 1]);
    }
    o[2 * (w - 1)] = rmin[w - 1];
    o[2 * (w - 1) + 1] = rmax[w - 1];
  }
}

// The range bicubic() clamps its value to at (x, y), from blockRanges(): the same clamping of the
// position, so bicubic(x, y) lies in [lo, hi] bit for bit (the min / max of the same four values).
inline void bicubicRange(const float* lohi, int w, int h, float x, float y, float* lo, float* hi) {
  x = std::clamp(x, 0.0f, static_cast<float>(w - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(h - 1));
  const size_t at = static_cast<size_t>(static_cast<int>(y)) * w + static_cast<int>(x);
  *lo = lohi[2 * at];
  *hi = lohi[2 * at + 1];
}
}  // namespace

namespace {
// Pixel i's reach (stepWarped): c0 = c1 = nullptr for straight paths.
inline float pixelReach(const float* d0, const float* d1, const float* c0, const float* c1, int i) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const float s0 = d0[2 * i] * d0[2 * i] + d0[2 * i + 1] * d0[2 * i + 1];
  const float s1 = d1[2 * i] * d1[2 * i] + d1[2 * i + 1] * d1[2 * i + 1];
  if (std::isnan(s0) || std::isnan(s1)) return kInf;
  if (c0 == nullptr) return std::sqrt(std::max(s0, s1));
  const float k0 = std::sqrt(c0[2 * i] * c0[2 * i] + c0[2 * i + 1] * c0[2 * i + 1]);
  const float k1 = std::sqrt(c1[2 * i] * c1[2 * i] + c1[2 * i + 1] * c1[2 * i + 1]);
  if (std::isnan(k0) || std::isnan(k1)) return kInf;
  return std::max(std::sqrt(s0) + 0.5f * k0, std::sqrt(s1) + 0.5f * k1);
}

// Where pixel (x, y)'s sample at fraction a looks up L0 (x0, y0) and L1 (x1, y1): along the
// surface's path through the interval, x - (a d0 + a (1 - a) c0) and x + ((1 - a) d1 +
// a (1 - a) c1) (EventGenerator::stepWarped). With c0 = c1 = 0 (straight paths) these are
// x - a d0 and x + (1 - a) d1 bit for bit: adding b * 0 = +0 changes no value but the sign of a
// zero, which x - u and x + u do not see. warpBounds' SSE lanes use the same operations.
struct WarpPositions {
  float x0, y0, x1, y1;
};
inline WarpPositions warpPositions(int x, int y, float a, float d0x, float d0y, float d1x,
                                   float d1y, float c0x, float c0y, float c1x, float c1y) {
  const float oma = 1 - a, b = a * oma;
  return {x - (a * d0x + b * c0x), y - (a * d0y + b * c0y), x + (oma * d1x + b * c1x),
          y + (oma * d1y + b * c1y)};
}

#if ESVIO_WARP_AVX2
// warpBounds' lanes eight at a time where the CPU has AVX2 (chosen at run time): the same IEEE
// operations per lane as the SSE2 lanes (the file is compiled without contraction and this
// function's target has no FMA), the (lo, hi) pairs fetched by 64-bit gathers. Returns the
// sample after the last group (n or up to 7 past it).
__attribute__((target("avx2"))) int warpBoundsAvx2(const float* lohi0, const float* lohi1, int w,
                                                   int h, float scale_f, int x, int y, float d0x,
                                                   float d0y, float d1x, float d1y, float c0x,
                                                   float c0y, float c1x, float c1y, int n,
                                                   float* lo, float* hi) {
  const __m256 fn = _mm256_set1_ps(static_cast<float>(n)), one = _mm256_set1_ps(1.0f),
               scale = _mm256_set1_ps(scale_f), zero = _mm256_setzero_ps(),
               wmax = _mm256_set1_ps(static_cast<float>(w - 1)),
               hmax = _mm256_set1_ps(static_cast<float>(h - 1)),
               fw = _mm256_set1_ps(static_cast<float>(w));
  const __m256 fx = _mm256_set1_ps(static_cast<float>(x)),
               fy = _mm256_set1_ps(static_cast<float>(y));
  const __m256 v0x = _mm256_set1_ps(d0x), v0y = _mm256_set1_ps(d0y), v1x = _mm256_set1_ps(d1x),
               v1y = _mm256_set1_ps(d1y);
  const __m256 k0x = _mm256_set1_ps(c0x), k0y = _mm256_set1_ps(c0y), k1x = _mm256_set1_ps(c1x),
               k1y = _mm256_set1_ps(c1y);
  const __m256 lane = _mm256_set_ps(7, 6, 5, 4, 3, 2, 1, 0);
  int k = 1;
  // Lanes past n - 1 (a > 1) are computed and stored too: their positions are clamped like any
  // (a NaN one to 0 by max_ps), the caller's buffer has room for them, and no one reads them.
  for (; k < n; k += 8) {
    // k + j as a float is (float)(k + j) exactly: integers far below 2^24.
    const __m256 kk = _mm256_add_ps(_mm256_set1_ps(static_cast<float>(k)), lane);
    const __m256 a = _mm256_div_ps(kk, fn), oma = _mm256_sub_ps(one, a), b = _mm256_mul_ps(a, oma);
    __m256 p0x = _mm256_sub_ps(fx, _mm256_add_ps(_mm256_mul_ps(a, v0x), _mm256_mul_ps(b, k0x)));
    __m256 p0y = _mm256_sub_ps(fy, _mm256_add_ps(_mm256_mul_ps(a, v0y), _mm256_mul_ps(b, k0y)));
    __m256 p1x = _mm256_add_ps(fx, _mm256_add_ps(_mm256_mul_ps(oma, v1x), _mm256_mul_ps(b, k1x)));
    __m256 p1y = _mm256_add_ps(fy, _mm256_add_ps(_mm256_mul_ps(oma, v1y), _mm256_mul_ps(b, k1y)));
    p0x = _mm256_mul_ps(scale, p0x);
    p0y = _mm256_mul_ps(scale, p0y);
    p1x = _mm256_mul_ps(scale, p1x);
    p1y = _mm256_mul_ps(scale, p1y);
    // The flat indices (clamped, truncated, y * w + x in float) and the (lo, hi) pairs there,
    // by 64-bit gathers: [lo0 hi0 lo1 hi1 | lo2 hi2 lo3 hi3] and [lo4 .. hi7] de-interleaved
    // to lo0 .. lo7 and hi0 .. hi7. Written out: lambdas would not inherit the target.
    __m256 l[2], u[2];
    const __m256 px[2] = {p0x, p1x}, py[2] = {p0y, p1y};
    const float* lohi[2] = {lohi0, lohi1};
    for (int s = 0; s < 2; ++s) {
      const __m256 cx = _mm256_min_ps(_mm256_max_ps(px[s], zero), wmax);
      const __m256 cy = _mm256_min_ps(_mm256_max_ps(py[s], zero), hmax);
      const __m256 xi = _mm256_cvtepi32_ps(_mm256_cvttps_epi32(cx));
      const __m256 yi = _mm256_cvtepi32_ps(_mm256_cvttps_epi32(cy));
      const __m256i at = _mm256_cvtps_epi32(_mm256_add_ps(_mm256_mul_ps(yi, fw), xi));
      const long long* base = reinterpret_cast<const long long*>(lohi[s]);
      const __m256 A =
          _mm256_castsi256_ps(_mm256_i32gather_epi64(base, _mm256_castsi256_si128(at), 8));
      const __m256 B =
          _mm256_castsi256_ps(_mm256_i32gather_epi64(base, _mm256_extracti128_si256(at, 1), 8));
      l[s] = _mm256_castpd_ps(_mm256_permute4x64_pd(
          _mm256_castps_pd(_mm256_shuffle_ps(A, B, _MM_SHUFFLE(2, 0, 2, 0))), 0xD8));
      u[s] = _mm256_castpd_ps(_mm256_permute4x64_pd(
          _mm256_castps_pd(_mm256_shuffle_ps(A, B, _MM_SHUFFLE(3, 1, 3, 1))), 0xD8));
    }
    const __m256 l0 = l[0], u0 = u[0], l1 = l[1], u1 = u[1];
    _mm256_storeu_ps(lo + k, _mm256_add_ps(_mm256_mul_ps(oma, l0), _mm256_mul_ps(a, l1)));
    _mm256_storeu_ps(hi + k, _mm256_add_ps(_mm256_mul_ps(oma, u0), _mm256_mul_ps(a, u1)));
  }
  return k;
}
#endif

// The bounds of a pixel's warped samples k = 1 .. n - 1 (lo[k], hi[k]): (1 - a) r0 + a r1 with
// a = k / n and r0, r1 the 2 x 2 ranges (blockRanges) of its two lookups, the positions, their
// clamping and the blend computed as bicubicRange() and the scalar expression do, so that each
// sample lies in [lo[k], hi[k]] bit for bit. With SSE2 four samples at a time (eight with AVX2
// from six samples on: warpBoundsAvx2): the same IEEE
// operations per lane (no fused multiply-add: event_generator.cpp is compiled without
// contraction), the flat index y * w + x formed in float, exact below 2^24 (else scalar).
void warpBounds(const float* lohi0, const float* lohi1, int w, int h, bool half, int x, int y,
                float d0x, float d0y, float d1x, float d1y, float c0x, float c0y, float c1x,
                float c1y, int n, float* lo, float* hi) {
  int k = 1;
#if ESVIO_WARP_AVX2
  if (n > 5 && static_cast<double>(w) * h < 16777216.0 && detail::warpAvx2())
    k = warpBoundsAvx2(lohi0, lohi1, w, h, half ? 2.0f : 1.0f, x, y, d0x, d0y, d1x, d1y, c0x, c0y,
                       c1x, c1y, n, lo, hi);
#endif
#if defined(__SSE2__)
  if (static_cast<double>(w) * h < 16777216.0) {
    const __m128 fn = _mm_set1_ps(static_cast<float>(n)), one = _mm_set1_ps(1.0f),
                 scale = _mm_set1_ps(half ? 2.0f : 1.0f), zero = _mm_setzero_ps(),
                 wmax = _mm_set1_ps(static_cast<float>(w - 1)),
                 hmax = _mm_set1_ps(static_cast<float>(h - 1)),
                 fw = _mm_set1_ps(static_cast<float>(w));
    const __m128 fx = _mm_set1_ps(static_cast<float>(x)), fy = _mm_set1_ps(static_cast<float>(y));
    const __m128 v0x = _mm_set1_ps(d0x), v0y = _mm_set1_ps(d0y), v1x = _mm_set1_ps(d1x),
                 v1y = _mm_set1_ps(d1y);
    const __m128 k0x = _mm_set1_ps(c0x), k0y = _mm_set1_ps(c0y), k1x = _mm_set1_ps(c1x),
                 k1y = _mm_set1_ps(c1y);
    auto index = [&](__m128 px, __m128 py) {
      px = _mm_min_ps(_mm_max_ps(px, zero), wmax);
      py = _mm_min_ps(_mm_max_ps(py, zero), hmax);
      const __m128 xi = _mm_cvtepi32_ps(_mm_cvttps_epi32(px));
      const __m128 yi = _mm_cvtepi32_ps(_mm_cvttps_epi32(py));
      return _mm_cvtps_epi32(_mm_add_ps(_mm_mul_ps(yi, fw), xi));
    };
    // The (lo, hi) pairs at four flat indices: one 8-byte load each, then de-interleaved.
    auto gather = [](const float* lohi, const int32_t* at, __m128* lo, __m128* hi) {
      auto pair = [&](int k) { return reinterpret_cast<const __m64*>(lohi + 2 * at[k]); };
      const __m128 a = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), pair(0)), pair(1));
      const __m128 b = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), pair(2)), pair(3));
      *lo = _mm_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0));
      *hi = _mm_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1));
    };
    for (; k < n; k += 4) {  // the last group's lanes past n - 1 as in warpBoundsAvx2
      const __m128 kk = _mm_set_ps(static_cast<float>(k + 3), static_cast<float>(k + 2),
                                   static_cast<float>(k + 1), static_cast<float>(k));
      const __m128 a = _mm_div_ps(kk, fn), oma = _mm_sub_ps(one, a), b = _mm_mul_ps(a, oma);
      __m128 p0x = _mm_sub_ps(fx, _mm_add_ps(_mm_mul_ps(a, v0x), _mm_mul_ps(b, k0x)));
      __m128 p0y = _mm_sub_ps(fy, _mm_add_ps(_mm_mul_ps(a, v0y), _mm_mul_ps(b, k0y)));
      __m128 p1x = _mm_add_ps(fx, _mm_add_ps(_mm_mul_ps(oma, v1x), _mm_mul_ps(b, k1x)));
      __m128 p1y = _mm_add_ps(fy, _mm_add_ps(_mm_mul_ps(oma, v1y), _mm_mul_ps(b, k1y)));
      // Always multiplied (by 2 with half-pixel images, else by 1: exact), no branch: GCC 12 with
      // AVX-512VL turned `if (half)` here into a multiply masked by the bool's byte, which scaled
      // lane 0 only (found in review with -march=native when the function is not inlined).
      p0x = _mm_mul_ps(scale, p0x);
      p0y = _mm_mul_ps(scale, p0y);
      p1x = _mm_mul_ps(scale, p1x);
      p1y = _mm_mul_ps(scale, p1y);
      alignas(16) int32_t i0[4], i1[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(i0), index(p0x, p0y));
      _mm_store_si128(reinterpret_cast<__m128i*>(i1), index(p1x, p1y));
      __m128 l0, u0, l1, u1;
      gather(lohi0, i0, &l0, &u0);
      gather(lohi1, i1, &l1, &u1);
      _mm_storeu_ps(lo + k, _mm_add_ps(_mm_mul_ps(oma, l0), _mm_mul_ps(a, l1)));
      _mm_storeu_ps(hi + k, _mm_add_ps(_mm_mul_ps(oma, u0), _mm_mul_ps(a, u1)));
    }
  }
#endif
  for (; k < n; ++k) {
    const float a = static_cast<float>(k) / static_cast<float>(n);
    const WarpPositions q = warpPositions(x, y, a, d0x, d0y, d1x, d1y, c0x, c0y, c1x, c1y);
    float l0, u0, l1, u1;
    if (half) {
      bicubicRange(lohi0, w, h, 2 * q.x0, 2 * q.y0, &l0, &u0);
      bicubicRange(lohi1, w, h, 2 * q.x1, 2 * q.y1, &l1, &u1);
    } else {
      bicubicRange(lohi0, w, h, q.x0, q.y0, &l0, &u0);
      bicubicRange(lohi1, w, h, q.x1, q.y1, &l1, &u1);
    }
    lo[k] = (1 - a) * l0 + a * l1;
    hi[k] = (1 - a) * u0 + a * u1;
  }
}

}  // namespace

void EventGenerator::stepWarped(const cv::Mat& L0m, const cv::Mat& d0m, const cv::Mat& L1m,
                                const cv::Mat& d1m, const cv::Mat& intensity1, double sample_px,
                                int max_samples, double t, core::EventArray* out,
                                const cv::Mat* H0m, const cv::Mat* H1m, const cv::Mat* C0m,
                                const cv::Mat* C1m) {
  beginWarped(L0m, d0m, L1m, d1m, intensity1, sample_px, max_samples, t, 1, H0m, H1m, C0m, C1m);
  warpBand(0);
  endWarped(out);
}

void EventGenerator::beginWarped(const cv::Mat& L0m, const cv::Mat& d0m, const cv::Mat& L1m,
                                 const cv::Mat& d1m, const cv::Mat& intensity1, double sample_px,
                                 int max_samples, double t, int bands, const cv::Mat* H0m,
                                 const cv::Mat* H1m, const cv::Mat* C0m, const cv::Mat* C1m,
                                 bool l0_is_last_l1) {
  job_.active = false;
  // The last step's ranges of its L1 / H1, if this step's L0 / H0 is that image (below).
  const void* ranges_of = ranges_of_;
  const void* pixel_ranges_of = pixel_ranges_of_;
  ranges_of_ = pixel_ranges_of_ = nullptr;
  checkImage(intensity1);
  if (!initialized_) throw std::logic_error("EventGenerator::stepWarped before reset");
  if (!(t > t_)) throw std::invalid_argument("EventGenerator: time must increase");
  auto check = [&](const cv::Mat& m, int type, const char* what) {
    if (m.type() != type || m.cols != width_ || m.rows != height_ || !m.isContinuous())
      throw std::invalid_argument(std::string("EventGenerator::stepWarped: bad ") + what);
  };
  check(L0m, CV_32FC1, "L0");
  check(L1m, CV_32FC1, "L1");
  check(d0m, CV_32FC2, "d0");
  check(d1m, CV_32FC2, "d1");
  const bool half = H0m != nullptr || H1m != nullptr;
  const int hw = 2 * width_ - 1, hh = 2 * height_ - 1;
  if (half) {
    if (!H0m || !H1m) throw std::invalid_argument("EventGenerator::stepWarped: H0 without H1");
    for (const cv::Mat* H : {H0m, H1m})
      if (H->type() != CV_32FC1 || H->cols != hw || H->rows != hh || !H->isContinuous())
        throw std::invalid_argument("EventGenerator::stepWarped: bad half-pixel image");
  }
  const bool curved = C0m != nullptr || C1m != nullptr;
  if (curved) {
    if (!C0m || !C1m)
      throw std::invalid_argument("EventGenerator::stepWarped: c0 and c1 go together");
    check(*C0m, CV_32FC2, "c0");
    check(*C1m, CV_32FC2, "c1");
  }
  const float* c0 = curved ? C0m->ptr<float>() : nullptr;
  const float* c1 = curved ? C1m->ptr<float>() : nullptr;
  const float* H0 = half ? H0m->ptr<float>() : nullptr;
  const float* H1 = half ? H1m->ptr<float>() : nullptr;
  if (!(sample_px > 0.0) || max_samples < 1)
    throw std::invalid_argument(
        "EventGenerator::stepWarped: sample_px must be > 0, max_samples >= 1");
  const double t0 = t_, dt = t - t_;
  const float* L0 = L0m.ptr<float>();
  const float* L1 = L1m.ptr<float>();
  const float* d0 = d0m.ptr<float>();
  const float* d1 = d1m.ptr<float>();
  const float* I = intensity1.ptr<float>();
  const bool lowpass = opt_.lowpass_cutoff_hz > 0.0;
  const float inv_step = static_cast<float>(1.0 / sample_px);

  // Exact shortcut. Every warped sample of pixel x is a convex blend of two lookups, each clamped
  // to the range of the 2 x 2 pixels around a point within its reach (below) <= R - 1 of x, so
  // it lies within
  // [min, max] of L0 and L1 over the (2R + 1)^2 window around x (and the low-pass output within
  // that range and the current L). A pixel whose window range sits strictly inside its
  // threshold band fires no event whatever the path: it takes L1 without being sampled (not with
  // the low-pass filter, whose state after n sub-steps depends on the path).
  // A pixel's reach: how far its lookups go from it, and the length its samples are spaced
  // along. Straight paths: max(|d0|, |d1|). Curved ones: |a d + a (1 - a) c| <= |d| + |c| / 4,
  // and the path is at most |d| + |c| / 2 long; the reach takes the latter. Infinite where a
  // component is not finite (std::max would drop a NaN): such a pixel takes one sample, L1, and
  // no NaN position reaches a lookup's int cast.
  auto reach = [&](int i) { return pixelReach(d0, d1, c0, c1, i); };
  // Curved reaches are kept for the pixel loop (four square roots a pixel, made once).
  float r_f = 0.0f;
  if (curved) {
    reach_buffer_.resize(static_cast<size_t>(width_) * height_);
    for (int i = 0; i < width_ * height_; ++i) {
      reach_buffer_[i] = reach(i);
      r_f = std::max(r_f, reach_buffer_[i]);
    }
  } else {
    float d_max = 0.0f;
    for (int i = 0; i < width_ * height_; ++i)
      d_max = std::max({d_max, d0[2 * i] * d0[2 * i] + d0[2 * i + 1] * d0[2 * i + 1],
                        d1[2 * i] * d1[2 * i] + d1[2 * i + 1] * d1[2 * i + 1]});
    r_f = std::sqrt(d_max);
  }
  // Beyond 63 px (a sampler prediction far off) the window would be costly: no skipping then.
  const bool can_skip = !lowpass && std::isfinite(r_f) && r_f <= 63.0f && detail::warpWindowSkip();
  const int R = can_skip ? static_cast<int>(std::ceil(r_f)) + 1 : 1;
  // The 2 x 2 ranges of the lookups (blockRanges): for the per-sample bound below, and with
  // half-pixel images for the per-pixel windows.
  const bool bounds = !lowpass && opt_.warp_sample_bounds;
  // What side 0 reads is what side 1 read at the last step when the caller says L0 / H0 is that
  // step's L1 / H1 (the same image, unchanged; the pointers are checked too): its ranges are
  // taken over, not made again.
  const cv::Mat& src0 = half ? *H0m : L0m;
  const cv::Mat& src1 = half ? *H1m : L1m;
  const bool take_over = l0_is_last_l1 && src0.data != nullptr && ranges_of == src0.data;
  if (bounds || (can_skip && half)) {
    if (take_over)
      std::swap(block_range_[0], block_range_[1]);
    else
      blockRanges(src0, &block_range_[0], &block_rows_);
    blockRanges(src1, &block_range_[1], &block_rows_);
  }
  // With half-pixel images a lookup within R - 1 px of x reads half pixels within 2 R - 1 of
  // (2x, 2y); those lie in the 3 x 3 half-pixel blocks around (2x', 2y') of the pixels x'
  // within R of x: the range is taken per block first, then over the window as without them.
  // The 3 x 3 block around (2x, 2y) (replicated at the borders) is the union of the 2 x 2 blocks
  // at (2x - 1 or 2x, 2y - 1 or 2y), each clamped to >= 0: the same values, as a min / max of
  // four entries of blockRanges' images (before 2026-12-24 (night): a 3 x 3 erode / dilate of the
  // half-pixel image).
  auto blockRange = [&](int which, bool max) -> const cv::Mat& {
    const cv::Mat& B = block_range_[which];
    cv::Mat& out = pixel_range_[2 * which + (max ? 1 : 0)];
    out.create(height_, width_, CV_32FC1);
    const int channel = max ? 1 : 0;
    for (int y = 0; y < height_; ++y) {
      const float* r0 = B.ptr<float>(std::max(2 * y - 1, 0)) + channel;
      const float* r1 = B.ptr<float>(2 * y) + channel;
      float* o = out.ptr<float>(y);
      for (int x = 0; x < width_; ++x) {
        const int c0 = 2 * std::max(2 * x - 1, 0), c1 = 4 * x;
        o[x] = max ? std::max(std::max(r0[c0], r0[c1]), std::max(r1[c0], r1[c1]))
                   : std::min(std::min(r0[c0], r0[c1]), std::min(r1[c0], r1[c1]));
      }
    }
    return out;
  };
  // The window ranges, per pixel radius. A pixel's own reach r bounds its lookups, so the window
  // of radius ceil(r) + 1 around it suffices; one window of the largest radius R for all pixels
  // (before 2026-12-25, late) passed over 24 % of the office's moving pixels, their own radii
  // would pass over 46 %. So the ranges are made for radii 2, 4, 8, ... below R and R itself,
  // each from the one before (a min over a window of radius a of mins over windows of radius b
  // is the min over radius a + b, replicated borders included), and a pixel reads the smallest
  // radius >= its own. Both renders' ranges are merged first (the skip needs only their union):
  // two images to filter, not four.
  int levels = 0;
  if (can_skip) {
    cv::Mat &lo_src = window_src_[0], &hi_src = window_src_[1];
    if (half) {
      if (take_over && pixel_ranges_of == src0.data) {
        std::swap(pixel_range_[0], pixel_range_[2]);
        std::swap(pixel_range_[1], pixel_range_[3]);
      } else {
        blockRange(0, false);
        blockRange(0, true);
      }
      cv::min(pixel_range_[0], blockRange(1, false), lo_src);
      cv::max(pixel_range_[1], blockRange(1, true), hi_src);
    } else {
      cv::min(L0m, L1m, lo_src);
      cv::max(L0m, L1m, hi_src);
    }
    int radius = 0;
    for (int r = 2;; r *= 2) {
      const int next = std::min(r, R);
      const int grow = next - radius;
      const cv::Mat window =
          cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * grow + 1, 2 * grow + 1));
      cv::erode(levels == 0 ? lo_src : window_range_[2 * (levels - 1)], window_range_[2 * levels],
                window, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
      cv::dilate(levels == 0 ? hi_src : window_range_[2 * (levels - 1) + 1],
                 window_range_[2 * levels + 1], window, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
      level_radius_[levels++] = next;
      radius = next;
      if (next == R) break;
    }
  }
  const float* block0 = bounds ? block_range_[0].ptr<float>() : nullptr;
  const float* block1 = bounds ? block_range_[1].ptr<float>() : nullptr;
  // Per pixel: the bounds of its samples (at most max_samples, + 7 for the last group of eight).
  // A pixel takes at most min(max_samples, ceil(r_f / sample_px)) samples (its reach <= r_f).
  const size_t n_cap = static_cast<size_t>(
      std::isfinite(r_f) ? std::min(static_cast<double>(max_samples),
                                    std::ceil(static_cast<double>(r_f * inv_step)) + 1.0)
                         : static_cast<double>(max_samples));
  job_ = WarpJob{};
  job_.L0 = L0;
  job_.L1 = L1;
  job_.d0 = d0;
  job_.d1 = d1;
  job_.c0 = c0;
  job_.c1 = c1;
  job_.H0 = H0;
  job_.H1 = H1;
  job_.I = I;
  // This step's side-1 ranges, for the next step to take over.
  if (bounds || (can_skip && half)) ranges_of_ = src1.data;
  if (can_skip && half) pixel_ranges_of_ = src1.data;
  // level_of[r]: the smallest level whose radius is >= r (r <= R).
  for (int l = 0, r = 0; l < levels; ++l)
    for (; r <= level_radius_[l]; ++r) job_.level_of[r] = l;
  for (int l = 0; l < levels; ++l) {
    job_.range_lo[l] = window_range_[2 * l].ptr<float>();
    job_.range_hi[l] = window_range_[2 * l + 1].ptr<float>();
  }
  job_.block0 = block0;
  job_.block1 = block1;
  job_.half = half;
  job_.curved = curved;
  job_.lowpass = lowpass;
  job_.can_skip = can_skip;
  job_.bounds = bounds;
  job_.hw = hw;
  job_.hh = hh;
  job_.max_samples = max_samples;
  job_.inv_step = inv_step;
  job_.t0 = t0;
  job_.dt = dt;
  job_.t = t;
  job_.n_cap = n_cap;
  job_.active = true;
  // Rows are split only where pixels are independent within the step: per-event threshold
  // noise draws from one generator in pixel order.
  const int nb = rowsIndependent() ? std::clamp(bands, 1, height_) : 1;
  bands_.resize(static_cast<size_t>(nb));
  for (int b = 0; b < nb; ++b) {
    WarpBand& band = bands_[b];
    band.y0 = static_cast<int>(static_cast<int64_t>(height_) * b / nb);
    band.y1 = static_cast<int>(static_cast<int64_t>(height_) * (b + 1) / nb);
    band.pending.clear();
    band.samples = band.evaluated = 0;
    band.done = false;
  }
}

int EventGenerator::warpBands() const { return job_.active ? static_cast<int>(bands_.size()) : 0; }

void EventGenerator::warpBand(int b) {
  if (!job_.active || b < 0 || b >= static_cast<int>(bands_.size()) || bands_[b].done)
    throw std::logic_error("EventGenerator::warpBand: no such band pending");
  WarpBand& band = bands_[b];
  const WarpJob& j = job_;
  const float *L0 = j.L0, *L1 = j.L1, *d0 = j.d0, *d1 = j.d1, *c0 = j.c0, *c1 = j.c1, *H0 = j.H0,
              *H1 = j.H1, *I = j.I, *block0 = j.block0, *block1 = j.block1;
  const bool half = j.half, curved = j.curved, lowpass = j.lowpass, can_skip = j.can_skip,
             bounds = j.bounds;
  const int hw = j.hw, hh = j.hh, max_samples = j.max_samples;
  const float inv_step = j.inv_step;
  const double t0 = j.t0, dt = j.dt;
  const size_t n_cap = j.n_cap;
  double* L = L_.ptr<double>();
  const double* ref = L_ref_.ptr<double>();
  const double* cp = cur_pos_.ptr<double>();
  const double* cn = cur_neg_.ptr<double>();
  auto reach = [&](int i) { return pixelReach(d0, d1, c0, c1, i); };
  std::vector<Pending>& pending = band.pending;
  if (bounds) band.bounds.resize(2 * (n_cap + 8));
  float* bound_lo = bounds ? band.bounds.data() : nullptr;
  float* bound_hi = bounds ? bound_lo + (n_cap + 8) : nullptr;
  uint64_t samples = 0, evaluated = 0;
  for (int y = band.y0, i = band.y0 * width_; y < band.y1; ++y) {
    for (int x = 0; x < width_; ++x, ++i) {
      const float d0x = d0[2 * i], d0y = d0[2 * i + 1], d1x = d1[2 * i], d1y = d1[2 * i + 1];
      const float c0x = curved ? c0[2 * i] : 0.0f, c0y = curved ? c0[2 * i + 1] : 0.0f,
                  c1x = curved ? c1[2 * i] : 0.0f, c1y = curved ? c1[2 * i + 1] : 0.0f;
      const float len = curved ? reach_buffer_[i] : reach(i);
      // Clamped as a float first: a huge or non-finite displacement must not reach the int cast.
      const float n_f =
          std::isfinite(len) ? std::min(std::ceil(len * inv_step), float(max_samples)) : 1.0f;
      int n = std::max(1, static_cast<int>(n_f));
      if (n > 1 && can_skip) {
        // The radius this pixel needs: its reach (finite here, <= r_f) rounded up, plus one.
        const int l = j.level_of[static_cast<int>(std::ceil(len)) + 1];
        const double lo = std::min(static_cast<double>(j.range_lo[l][i]), L[i]);
        const double hi = std::max(static_cast<double>(j.range_hi[l][i]), L[i]);
        if (hi < ref[i] + cp[i] && lo > ref[i] - cn[i]) n = 1;
      }
      // A pixel that moves less than sample_px gets one sample (L1 itself): the linear path.
      // Sample k of n (a = k / n); the last one is L1 itself.
      auto sample = [&](int k) -> double {
        if (k == n) return L1[i];
        const float a = static_cast<float>(k) / static_cast<float>(n);
        const WarpPositions q = warpPositions(x, y, a, d0x, d0y, d1x, d1y, c0x, c0y, c1x, c1y);
        const float s0 = half ? bicubic(H0, hw, hh, 2 * q.x0, 2 * q.y0)
                              : bicubic(L0, width_, height_, q.x0, q.y0);
        const float s1 = half ? bicubic(H1, hw, hh, 2 * q.x1, 2 * q.y1)
                              : bicubic(L1, width_, height_, q.x1, q.y1);
        return (1 - a) * s0 + a * s1;
      };
      if (!bounds) {
        samples += static_cast<uint64_t>(n - 1);
        evaluated += static_cast<uint64_t>(n - 1);
        double Lprev = L[i];
        double fc_decay = 0.0;
        if (lowpass) {
          const double fc = opt_.lowpass_cutoff_hz * std::max(static_cast<double>(I[i]), 0.05);
          fc_decay = 1.0 - std::exp(-2.0 * M_PI * fc * dt / n);
        }
        for (int k = 1; k <= n; ++k) {
          double Lk = sample(k);
          if (lowpass) Lk = Lprev + fc_decay * (Lk - Lprev);
          crossings(i, Lprev, Lk, t0 + dt * (k - 1) / n, dt / n, pending);
          Lprev = Lk;
        }
        L[i] = Lprev;
        continue;
      }
      // Exact shortcut per sample (EventGeneratorOptions::warp_sample_bounds). crossings() acts
      // only when its end value leaves the band (ref - cn, ref + cp), and then needs the start
      // value too. A bicubic lookup is clamped to the range of its four nearest pixels, and
      // (1 - a) s0 + a s1 in float rounding is monotone in s0 and s1 (a, 1 - a >= 0), so the same
      // blend of those ranges bounds the sample bit for bit: a sample whose bound lies inside the
      // band is not evaluated, and the previous one is evaluated only when a crossing needs it.
      // Same samples, same crossings, same random draws as sampling every one.
      double Lprev = L[i];
      bool prev_known = true;
      samples += static_cast<uint64_t>(n - 1);
      // The bounds of samples 1 .. n - 1 do not depend on the band: made first, four at a time.
      warpBounds(block0, block1, half ? hw : width_, half ? hh : height_, half, x, y, d0x, d0y, d1x,
                 d1y, c0x, c0y, c1x, c1y, n, bound_lo, bound_hi);
      // The band changes only where crossings() fires.
      double up = ref[i] + cp[i], down = ref[i] - cn[i];
      for (int k = 1; k <= n; ++k) {
        if (k < n) {
          const int next = firstOutsideBand(bound_lo, bound_hi, k, n, up, down);
          if (next > k) {
            prev_known = false;
            k = next;
          }
        }
        const double Lk = sample(k);
        if (k < n) ++evaluated;
        if (Lk < up && Lk > down) {
          Lprev = Lk;
          prev_known = true;
          continue;
        }
        if (!prev_known) {
          Lprev = sample(k - 1);
          ++evaluated;
        }
        crossings(i, Lprev, Lk, t0 + dt * (k - 1) / n, dt / n, pending);
        up = ref[i] + cp[i];
        down = ref[i] - cn[i];
        Lprev = Lk;
        prev_known = true;
      }
      L[i] = Lprev;
    }
  }
  band.samples = samples;
  band.evaluated = evaluated;
  band.done = true;
}

void EventGenerator::endWarped(core::EventArray* out) {
  if (!job_.active) throw std::logic_error("EventGenerator::endWarped without beginWarped");
  for (const WarpBand& band : bands_)
    if (!band.done) throw std::logic_error("EventGenerator::endWarped: a band was not run");
  // The bands in row order: pending_ as one pass over the pixels in index order makes it.
  pending_.clear();
  for (WarpBand& band : bands_) {
    pending_.insert(pending_.end(), band.pending.begin(), band.pending.end());
    warp_stats_.samples += band.samples;
    warp_stats_.evaluated += band.evaluated;
  }
  job_.active = false;
  emitPending(job_.t, out);
  t_ = job_.t;
}

}  // namespace esvio::sim

namespace esvio::sim {
bool eventGeneratorPreset(const std::string& name, EventGeneratorOptions* out) {
  EventGeneratorOptions o;
  if (name == "clean") {
  } else if (name == "default" || name == "dvxplorer") {
    o.threshold_mismatch = 0.03;
    o.refractory_period = 1e-4;
  } else if (name == "prophesee_gen3") {
    // Its recording has 1 % of same-pixel intervals below 27 us: the refractory period is
    // shorter than that.
    o.threshold_mismatch = 0.03;
    o.refractory_period = 2e-5;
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
