#pragma once
// Stable sort by time of events whose times lie (mostly) in (t0, t1], in linear time.
//
// A counting sort into n buckets of equal width over (t0, t1] (n = the number of events), then an
// insertion sort of each bucket (one or two events on average: the times of one interval are
// spread over it). The bucket index floor((t - t0) * n / (t1 - t0)), clamped to [0, n - 1], never
// decreases with t (rounded subtraction and multiplication are monotone), equal times share a
// bucket, and the scatter and the insertion sort keep the order of ties, so the result is
// std::stable_sort's, element for element. A bucket of more than 32 (bursts, ties) falls back to
// std::stable_sort, as does a short array or an empty interval. Used by NoiseInjector (it was 30 %
// of esvio_noise's time on VGA background noise) and EventGenerator (6 % of a VGA warp run).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esvio::sim {

/// Sorts `v` by its elements' member `t` (double), stably. `scratch` and `count` are reused
/// buffers; on return `v` holds the sorted elements (swapped with scratch).
template <class T>
void stableSortByTime(std::vector<T>& v, double t0, double t1, std::vector<T>& scratch,
                      std::vector<uint32_t>& count) {
  const auto earlier = [](const T& a, const T& b) { return a.t < b.t; };
  const std::size_t n = v.size();
  if (n < 64 || !(t1 > t0)) {
    std::stable_sort(v.begin(), v.end(), earlier);
    return;
  }
  const double scale = static_cast<double>(n) / (t1 - t0);
  const auto bucket = [&](double t) -> std::size_t {
    const double b = (t - t0) * scale;
    if (!(b > 0.0)) return 0;
    if (b >= static_cast<double>(n)) return n - 1;
    return static_cast<std::size_t>(b);
  };
  count.assign(n + 1, 0);
  for (const T& e : v) ++count[bucket(e.t) + 1];
  for (std::size_t b = 1; b <= n; ++b) count[b] += count[b - 1];
  scratch.resize(n);
  for (const T& e : v) scratch[count[bucket(e.t)]++] = e;
  // count[b] is now the end of bucket b, and the end of bucket b - 1 its begin.
  std::size_t begin = 0;
  for (std::size_t b = 0; b < n; ++b) {
    const std::size_t end = count[b];
    if (end - begin > 32) {
      std::stable_sort(scratch.begin() + begin, scratch.begin() + end, earlier);
    } else {
      for (std::size_t i = begin + 1; i < end; ++i) {
        const T e = scratch[i];
        std::size_t j = i;
        for (; j > begin && e.t < scratch[j - 1].t; --j) scratch[j] = scratch[j - 1];
        scratch[j] = e;
      }
    }
    begin = end;
  }
  v.swap(scratch);
}

}  // namespace esvio::sim
