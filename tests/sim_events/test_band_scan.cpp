#include "simulator/events/band_scan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace esvio::sim {
namespace {

int reference(const std::vector<float>& lo, const std::vector<float>& hi, int k, int n, double up,
              double down) {
  for (; k < n; ++k)
    if (!(static_cast<double>(hi[k]) < up && static_cast<double>(lo[k]) > down)) return k;
  return n;
}

// Bounds drawn next to the band's edges (the floats around them, and the edges themselves when
// they are floats), where a float comparison could decide otherwise than the double one.
TEST(BandScan, DecidesAsTheDoubleComparisonsNextToTheEdges) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-3.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 7), len(1, 41);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  int outside_at_float_neighbour = 0, decided = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    double up = uniform(rng);
    double down = up - 0.2 - 0.1 * uniform(rng);
    if (trial % 3 == 0) {  // edges that are floats
      up = static_cast<float>(up);
      down = static_cast<float>(down);
    }
    const float uf = static_cast<float>(up), df = static_cast<float>(down);
    auto near = [&](float f) -> float {
      switch (pick(rng)) {
        case 0:
          return std::nextafter(f, -kInf);
        case 1:
          return std::nextafter(f, kInf);
        case 2:
          return f;
        case 3:
          return trial % 50 == 0 ? kNaN : f;
        default:
          return f - 0.05f;  // well inside for hi, or below for lo
      }
    };
    const int n = len(rng);
    std::vector<float> lo(n + 4), hi(n + 4);
    for (int j = 0; j < n; ++j) {
      hi[j] = pick(rng) < 6 ? uf - 0.01f : near(uf);
      lo[j] = pick(rng) < 6 ? df + 0.01f : near(df);
    }
    const int k = std::uniform_int_distribution<int>(0, n)(rng);
    const int want = reference(lo, hi, k, n, up, down);
    ASSERT_EQ(firstOutsideBand(lo.data(), hi.data(), k, n, up, down), want)
        << "trial " << trial << " up " << up << " down " << down;
    ++decided;
    if (want < n && (hi[want] == uf || lo[want] == df)) ++outside_at_float_neighbour;
  }
  EXPECT_EQ(decided, 20000);
  EXPECT_GT(outside_at_float_neighbour, 500);  // the cases that matter were drawn
}

TEST(BandScan, InfiniteEdgesAndEmptyRanges) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::vector<float> lo(12, -1.0f), hi(12, 1.0f);
  EXPECT_EQ(firstOutsideBand(lo.data(), hi.data(), 0, 8, kInf, -kInf), 8);
  EXPECT_EQ(firstOutsideBand(lo.data(), hi.data(), 0, 8, 1.0, -kInf), 0);     // 1 < 1 is false
  EXPECT_EQ(firstOutsideBand(lo.data(), hi.data(), 0, 8, 1e300, -1e300), 8);  // beyond float
  EXPECT_EQ(firstOutsideBand(lo.data(), hi.data(), 5, 5, 2.0, -2.0), 5);
  std::vector<float> h2 = hi;
  h2[6] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(firstOutsideBand(lo.data(), h2.data(), 1, 8, 1e300, -1e300), 6);
}

}  // namespace
}  // namespace esvio::sim
