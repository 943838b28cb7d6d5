#include "estimator/frontend/corner_response.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace esvio::frontend {

namespace {
// Reflect-101 (OpenCV's BORDER_DEFAULT: ... 2 1 | 0 1 2 ... n-1 | n-2 ...), repeated for
// windows wider than the image.
int reflect101(int i, int n) {
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
  return i;
}

// Row kernels with restrict parameters: gcc vectorises these (a loop over nine pointers of one
// function body it did not: its run-time alias checks gave up).
void add3(const int32_t* __restrict a, const int32_t* __restrict b, const int32_t* __restrict c,
          int32_t* __restrict out, int n) {
  for (int x = 0; x < n; ++x) out[x] = a[x] + b[x] + c[x];
}
void addTo(const int32_t* __restrict a, int32_t* __restrict out, int n) {
  for (int x = 0; x < n; ++x) out[x] += a[x];
}
void product(const int16_t* __restrict a, const int16_t* __restrict b, int32_t* __restrict out,
             int n) {
  for (int x = 0; x < n; ++x) out[x] = static_cast<int32_t>(a[x]) * b[x];
}
// Sobel 3x3 of a row from the three image rows around it: the vertical pass [1 2 1] / [-1 0 1]
// (s, d, padded by one reflected column on each side by the caller), then the horizontal one.
void sobelVertical(const uint8_t* __restrict im, const uint8_t* __restrict i0,
                   const uint8_t* __restrict ip, int16_t* __restrict s, int16_t* __restrict d,
                   int n) {
  for (int x = 0; x < n; ++x) {
    s[x] = static_cast<int16_t>(im[x] + 2 * i0[x] + ip[x]);
    d[x] = static_cast<int16_t>(ip[x] - im[x]);
  }
}
void sobelHorizontal(const int16_t* __restrict s, const int16_t* __restrict d,
                     int16_t* __restrict gx, int16_t* __restrict gy, int n) {
  for (int x = 0; x < n; ++x) {
    gx[x] = static_cast<int16_t>(s[x + 2] - s[x]);
    gy[x] = static_cast<int16_t>(d[x] + 2 * d[x + 1] + d[x + 2]);
  }
}
}  // namespace

void ShiTomasiResponse::compute(const cv::Mat& image, int block_size) {
  if (image.type() != CV_8UC1 || image.cols < 2 || image.rows < 2)
    throw std::invalid_argument("ShiTomasiResponse: image must be CV_8UC1 and at least 2x2");
  if (block_size < 3 || block_size > 31 || block_size % 2 == 0)
    throw std::invalid_argument("ShiTomasiResponse: block_size must be odd in 3..31, got " +
                                std::to_string(block_size));
  const int W = image.cols, H = image.rows, r = block_size / 2, R = 2 * r + 1;
  eig_.create(H, W, CV_32FC1);
  // Row-streaming, so that the intermediate rows stay in cache: the horizontal window sums of
  // row j go to ring slot j % R, and output row y reads rows reflect101(y + k), k in [-r, r],
  // which all lie in [y - r, y + r], the last R rows computed.
  const int P = W + 2 * r;
  vs_.resize(W + 2);
  vd_.resize(W + 2);
  gx_.resize(W);
  gy_.resize(W);
  pxx_.resize(P);
  pxy_.resize(P);
  pyy_.resize(P);
  col_.resize(P);
  for (int k = 0; k < P; ++k) col_[k] = reflect101(k - r, W);
  for (auto* ring : {&hxx_, &hxy_, &hyy_}) ring->resize(static_cast<size_t>(R) * W);
  axx_.resize(W);
  axy_.resize(W);
  ayy_.resize(W);
  const double scale = 1.0 / (4.0 * block_size * 255.0);
  const float s2 = static_cast<float>(scale * scale);
  float mx = 0.0f;
  int computed = 0;  // rows [0, computed) have their window sums in the ring
  for (int y = 0; y < H; ++y) {
    for (; computed < std::min(H, y + r + 1); ++computed) windowSumsOfRow(image, computed, r);
    verticalSums(y, r, H, W);
    mx = std::max(mx, eigenvalueRow(eig_.ptr<float>(y), W, s2));
  }
  max_ = mx;
}

void ShiTomasiResponse::windowSumsOfRow(const cv::Mat& image, int j, int r) {
  const int W = image.cols, H = image.rows, R = 2 * r + 1;
  // 1. Sobel 3x3 (exact in int16: |d| <= 4 * 255).
  int16_t* s = vs_.data();
  int16_t* d = vd_.data();
  sobelVertical(image.ptr<uint8_t>(reflect101(j - 1, H)), image.ptr<uint8_t>(j),
                image.ptr<uint8_t>(reflect101(j + 1, H)), s + 1, d + 1, W);
  s[0] = s[2];
  d[0] = d[2];
  s[W + 1] = s[W - 1];
  d[W + 1] = d[W - 1];
  sobelHorizontal(s, d, gx_.data(), gy_.data(), W);
  // 2. Products and their horizontal window sums (reflect-101 columns, as cv::boxFilter pads
  //    the product images). |sum| <= 31 * 31 * 1020^2 < 2^31.
  int32_t* const q[3] = {pxx_.data(), pxy_.data(), pyy_.data()};
  product(gx_.data(), gx_.data(), q[0] + r, W);
  product(gx_.data(), gy_.data(), q[1] + r, W);
  product(gy_.data(), gy_.data(), q[2] + r, W);
  for (int32_t* p : q)
    for (int k = 0; k < r; ++k) {
      p[k] = p[col_[k] + r];
      p[W + r + k] = p[col_[W + r + k] + r];
    }
  const size_t o = static_cast<size_t>(j % R) * W;
  int32_t* const h[3] = {hxx_.data() + o, hxy_.data() + o, hyy_.data() + o};
  for (int c = 0; c < 3; ++c) {
    if (r == 1) {  // the default block of 3
      add3(q[c], q[c] + 1, q[c] + 2, h[c], W);
    } else {
      std::fill(h[c], h[c] + W, 0);
      for (int k = 0; k < R; ++k) addTo(q[c] + k, h[c], W);
    }
  }
}

void ShiTomasiResponse::verticalSums(int y, int r, int H, int W) {
  const int R = 2 * r + 1;
  const auto row = [&](const std::vector<int32_t>& ring, int k) {
    return ring.data() + static_cast<size_t>(reflect101(y + k, H) % R) * W;
  };
  const std::vector<int32_t>* ring[3] = {&hxx_, &hxy_, &hyy_};
  std::vector<int32_t>* out[3] = {&axx_, &axy_, &ayy_};
  for (int c = 0; c < 3; ++c) {
    if (r == 1) {
      add3(row(*ring[c], -1), row(*ring[c], 0), row(*ring[c], 1), out[c]->data(), W);
    } else {
      std::fill(out[c]->begin(), out[c]->end(), 0);
      for (int k = -r; k <= r; ++k) addTo(row(*ring[c], k), out[c]->data(), W);
    }
  }
}

float ShiTomasiResponse::eigenvalueRow(float* e, int W, float s2) const {
  // The smaller eigenvalue of [a b; b c] x 2 as OpenCV's calcMinEigenVal writes it:
  // (a + c) - sqrt((a - c)^2 + b^2), a and c the halved diagonal, on the derivatives' scale.
  const int32_t* axx = axx_.data();
  const int32_t* axy = axy_.data();
  const int32_t* ayy = ayy_.data();
  float mx = 0.0f;
  int x = 0;
#if defined(__SSE2__)
  // Four pixels at a time; the same operations in the same order as the scalar loop (SSE2 has
  // no fused multiply-add), so the two give identical floats.
  const __m128 half_s2 = _mm_set1_ps(0.5f * s2), v_s2 = _mm_set1_ps(s2);
  __m128 vmax = _mm_setzero_ps();
  for (; x + 4 <= W; x += 4) {
    const __m128 a = _mm_mul_ps(
        half_s2, _mm_cvtepi32_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(axx + x))));
    const __m128 b = _mm_mul_ps(
        v_s2, _mm_cvtepi32_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(axy + x))));
    const __m128 c = _mm_mul_ps(
        half_s2, _mm_cvtepi32_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(ayy + x))));
    const __m128 d = _mm_sub_ps(a, c);
    const __m128 l = _mm_sub_ps(_mm_add_ps(a, c),
                                _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(d, d), _mm_mul_ps(b, b))));
    _mm_storeu_ps(e + x, l);
    vmax = _mm_max_ps(vmax, l);
  }
  alignas(16) float lanes[4];
  _mm_store_ps(lanes, vmax);
  mx = std::max(std::max(lanes[0], lanes[1]), std::max(lanes[2], lanes[3]));
#endif
  for (; x < W; ++x) {
    const float a = (0.5f * s2) * static_cast<float>(axx[x]);
    const float b = s2 * static_cast<float>(axy[x]);
    const float c = (0.5f * s2) * static_cast<float>(ayy[x]);
    const float l = (a + c) - std::sqrt((a - c) * (a - c) + b * b);
    e[x] = l;
    mx = std::max(mx, l);
  }
  return mx;
}

bool ShiTomasiResponse::isLocalMaximum(int x, int y) const {
  const float v = eig_.at<float>(y, x);
  for (int yy = std::max(0, y - 1); yy <= std::min(eig_.rows - 1, y + 1); ++yy) {
    const float* row = eig_.ptr<float>(yy);
    for (int xx = std::max(0, x - 1); xx <= std::min(eig_.cols - 1, x + 1); ++xx)
      if (row[xx] > v) return false;
  }
  return true;
}

void ShiTomasiResponse::localMaxima(float thr, const cv::Mat& mask, int border,
                                    std::vector<Candidate>* out) const {
  const int w = eig_.cols, h = eig_.rows, b = std::max(0, border);
  if (mask.type() != CV_8UC1 || mask.size() != eig_.size())
    throw std::invalid_argument("ShiTomasiResponse::localMaxima: mask must be CV_8UC1 of the "
                                "image's size");
  for (int y = b; y < h - b; ++y) {
    const float* e = eig_.ptr<float>(y);
    const uint8_t* m = mask.ptr<uint8_t>(y);
    int x = b;
    const auto scalar = [&](int x_end) {
      for (; x < x_end; ++x)
        if (e[x] >= thr && m[x] && isLocalMaximum(x, y)) out->push_back({e[x], x, y});
    };
    if (y == 0 || y == h - 1) {  // the edge rows have no row above or below: bounds-checked
      scalar(w - b);
      continue;
    }
    if (x == 0) scalar(1);  // the edge column
#if defined(__SSE2__)
    // Interior, 4 pixels at a time: v >= threshold, v >= the largest of its 8 neighbours (the
    // same as "no neighbour is larger": responses are finite), mask set; then the set lanes.
    const float* up = eig_.ptr<float>(y - 1);
    const float* dn = eig_.ptr<float>(y + 1);
    const __m128 vthr = _mm_set1_ps(thr);
    const int x_end = std::min(w - b, w - 1);
    for (; x + 4 <= x_end; x += 4) {
      const __m128 v = _mm_loadu_ps(e + x);
      __m128 n = _mm_max_ps(_mm_loadu_ps(e + x - 1), _mm_loadu_ps(e + x + 1));
      n = _mm_max_ps(n, _mm_max_ps(_mm_loadu_ps(up + x - 1), _mm_loadu_ps(up + x)));
      n = _mm_max_ps(n, _mm_max_ps(_mm_loadu_ps(up + x + 1), _mm_loadu_ps(dn + x - 1)));
      n = _mm_max_ps(n, _mm_max_ps(_mm_loadu_ps(dn + x), _mm_loadu_ps(dn + x + 1)));
      int bits = _mm_movemask_ps(_mm_and_ps(_mm_cmpge_ps(v, vthr), _mm_cmpge_ps(v, n)));
      if (!bits) continue;
      alignas(16) float lanes[4];
      _mm_store_ps(lanes, v);
      for (int k = 0; k < 4; ++k)
        if ((bits >> k & 1) && m[x + k]) out->push_back({lanes[k], x + k, y});
    }
#endif
    scalar(w - b);
  }
}

}  // namespace esvio::frontend
