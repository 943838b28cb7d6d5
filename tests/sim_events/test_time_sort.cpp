// stableSortByTime (simulator/events/time_sort.h) against std::stable_sort, element for element:
// uniform times, heavy ties (bursts larger than the insertion-sort bucket), times outside the
// interval (clamped buckets), short arrays and an empty interval.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "simulator/events/time_sort.h"

namespace {

struct Item {
  double t;
  uint32_t id;  // the input position: a stable sort keeps ties in this order
};

std::vector<Item> reference(std::vector<Item> v) {
  std::stable_sort(v.begin(), v.end(), [](const Item& a, const Item& b) { return a.t < b.t; });
  return v;
}

void expectSameOrder(const std::vector<Item>& got, const std::vector<Item>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].t, want[i].t) << i;
    ASSERT_EQ(got[i].id, want[i].id) << i;
  }
}

TEST(TimeSort, EqualsStdStableSortElementForElement) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Item> scratch;
  std::vector<uint32_t> count;
  const double t0 = 10.0, t1 = 10.01;
  for (const int kind : {0, 1, 2, 3}) {
    for (const size_t n :
         {size_t{0}, size_t{5}, size_t{63}, size_t{64}, size_t{1000}, size_t{50000}}) {
      std::vector<Item> v(n);
      for (size_t i = 0; i < n; ++i) {
        double t = t0 + (t1 - t0) * u(rng);
        if (kind == 1) t = t0 + (t1 - t0) * std::floor(u(rng) * 20.0) / 20.0;  // bursts of ties
        if (kind == 2 && i % 7 == 0) t = i % 2 ? t0 - 1e-3 : t1 + 1e-3;        // outside
        if (kind == 3) t = t1;                                                 // all equal
        v[i] = {t, static_cast<uint32_t>(i)};
      }
      const std::vector<Item> want = reference(v);
      esvio::sim::stableSortByTime(v, t0, t1, scratch, count);
      SCOPED_TRACE(::testing::Message() << "kind " << kind << " n " << n);
      expectSameOrder(v, want);
    }
  }
  // An empty or reversed interval falls back to std::stable_sort; infinite times go to the end
  // buckets.
  for (const double t_end : {1.0, 0.5}) {
    std::vector<Item> v(200);
    for (size_t i = 0; i < v.size(); ++i)
      v[i] = {i % 3 == 0 ? 1.0 : 1.0 + 0.01 * u(rng), static_cast<uint32_t>(i)};
    const std::vector<Item> want = reference(v);
    esvio::sim::stableSortByTime(v, 1.0, t_end, scratch, count);
    SCOPED_TRACE(::testing::Message() << "interval (1, " << t_end << "]");
    expectSameOrder(v, want);
  }
  std::vector<Item> v(100);
  const double inf = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < v.size(); ++i)
    v[i] = {i % 10 == 0 ? (i % 20 == 0 ? inf : -inf) : t0 + (t1 - t0) * u(rng),
            static_cast<uint32_t>(i)};
  const std::vector<Item> want = reference(v);
  esvio::sim::stableSortByTime(v, t0, t1, scratch, count);
  expectSameOrder(v, want);
}

}  // namespace
