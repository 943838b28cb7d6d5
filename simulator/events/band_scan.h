#pragma once
// EventGenerator::stepWarped's scan of a pixel's sample bounds for the next sample that may leave
// its threshold band (exact shortcut per sample: EventGeneratorOptions::warp_sample_bounds).
//
// The bounds are floats and the band (down, up) is double. The scan must decide as the double
// comparisons hi < up && lo > down do, bit for bit, or events would change. With SSE2 it compares
// four bounds at a time in float: for a float f and u the largest float <= up, f < up holds iff
// f < u, or f == u and u < up; likewise f > down with d the smallest float >= down. A NaN bound
// is outside, as in double.
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace esvio::sim {

/// The first j in [k, n) with !(hi[j] < up && lo[j] > down), or n if there is none.
inline int firstOutsideBand(const float* lo, const float* hi, int k, int n, double up,
                            double down) {
#if defined(__SSE2__)
  if (k + 3 < n) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    float u = static_cast<float>(up), d = static_cast<float>(down);
    if (static_cast<double>(u) > up) u = std::nextafter(u, -kInf);
    if (static_cast<double>(d) < down) d = std::nextafter(d, kInf);
    // All ones where a bound equal to u (d) is inside too. Masks, not a vector chosen by a bool:
    // GCC 12 with AVX-512VL once turned such a choice into a mask of the bool's byte (warpBounds
    // in event_generator.cpp).
    const __m128 up_eq = _mm_castsi128_ps(_mm_set1_epi32(static_cast<double>(u) < up ? -1 : 0));
    const __m128 down_eq = _mm_castsi128_ps(_mm_set1_epi32(static_cast<double>(d) > down ? -1 : 0));
    const __m128 U = _mm_set1_ps(u), D = _mm_set1_ps(d);
    for (; k + 3 < n; k += 4) {
      const __m128 h = _mm_loadu_ps(hi + k), l = _mm_loadu_ps(lo + k);
      const __m128 below = _mm_or_ps(_mm_cmplt_ps(h, U), _mm_and_ps(_mm_cmpeq_ps(h, U), up_eq));
      const __m128 above = _mm_or_ps(_mm_cmpgt_ps(l, D), _mm_and_ps(_mm_cmpeq_ps(l, D), down_eq));
      const int inside = _mm_movemask_ps(_mm_and_ps(below, above));
      if (inside != 0xF) return k + __builtin_ctz(~inside & 0xF);
    }
  }
#endif
  for (; k < n; ++k)
    if (!(hi[k] < up && lo[k] > down)) return k;
  return n;
}

}  // namespace esvio::sim
