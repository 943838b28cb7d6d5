// The definitions of estimator/core/order_statistics.h, value for value (the numbers in the
// comments are numpy's: np.median, np.percentile(..., method="linear" | "nearest")).
#include "estimator/core/order_statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace esvio::core {
namespace {

const std::vector<double> kOneToTen = {5, 1, 4, 2, 3, 6, 7, 8, 9, 10};  // unsorted on purpose

TEST(OrderStatistics, MedianAveragesTheMiddlePairOfAnEvenSample) {
  EXPECT_EQ(median({5.0, 0.0, 1.0}), 1.0);
  EXPECT_EQ(median({3.0, 1.0, 4.0, 2.0}), 2.5);
  EXPECT_EQ(median(kOneToTen), 5.5);
  EXPECT_EQ(median({7.0}), 7.0);
  EXPECT_EQ(median({2.0, 2.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(median({1.0, std::numeric_limits<double>::infinity()}),
            std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(median({})));
}

TEST(OrderStatistics, LinearIsNumpysDefaultPercentile) {
  EXPECT_EQ(quantileLinear({1.0, 2.0, 3.0, 4.0}, 0.25), 1.75);  // h = 0.75
  EXPECT_EQ(quantileLinear({4.0, 3.0, 2.0, 1.0}, 0.5), 2.5);
  EXPECT_EQ(quantileLinear(kOneToTen, 0.0), 1.0);
  EXPECT_EQ(quantileLinear(kOneToTen, 1.0), 10.0);
  EXPECT_EQ(quantileLinear(kOneToTen, 0.5), 5.5);
  EXPECT_DOUBLE_EQ(quantileLinear(kOneToTen, 0.9), 9.1);  // h = 8.1
  std::vector<double> hundred(100);
  for (int i = 0; i < 100; ++i) hundred[i] = 100 - i;
  EXPECT_DOUBLE_EQ(quantileLinear(hundred, 0.99), 99.01);  // h = 98.01
  EXPECT_EQ(quantileLinear({3.0}, 0.99), 3.0);
  EXPECT_TRUE(std::isnan(quantileLinear({}, 0.5)));
}

TEST(OrderStatistics, UpperIsTheSmallestSampleAboveTheFraction) {
  EXPECT_EQ(quantileUpper(kOneToTen, 0.5), 6.0);  // x_(5): F(5) = 0.5 is not > 0.5
  EXPECT_EQ(quantileUpper(kOneToTen, 0.9), 10.0);
  EXPECT_EQ(quantileUpper(kOneToTen, 0.25), 3.0);  // x_(floor(2.5))
  EXPECT_EQ(quantileUpper(kOneToTen, 0.2), 3.0);   // F(2) = 0.2 is not > 0.2
  EXPECT_EQ(quantileUpper(kOneToTen, 0.0), 1.0);
  EXPECT_EQ(quantileUpper(kOneToTen, 1.0), 10.0);  // clamped to x_(n-1)
  EXPECT_EQ(quantileUpper(std::vector<double>{5.0, 0.0, 1.0}, 0.5), 1.0);
  // Floats stay floats (the tracker's residual gates).
  EXPECT_EQ(quantileUpper(std::vector<float>{3.0f, 1.0f, 2.0f, 4.0f}, 0.5), 3.0f);
  EXPECT_TRUE(std::isnan(quantileUpper(std::vector<float>{}, 0.5)));
}

TEST(OrderStatistics, NearestRoundsTheLinearPositionHalfUp) {
  EXPECT_EQ(quantileNearest(kOneToTen, 0.5), 6.0);   // h = 4.5 -> 5 (numpy "nearest": 5 -> x_(4))
  EXPECT_EQ(quantileNearest(kOneToTen, 0.9), 9.0);   // h = 8.1 -> 8
  EXPECT_EQ(quantileNearest(kOneToTen, 0.25), 3.0);  // h = 2.25 -> 2
  EXPECT_EQ(quantileNearest({1.0, 2.0, 3.0}, 0.25), 2.0);  // h = 0.5 -> 1
  EXPECT_EQ(quantileNearest(kOneToTen, 1.0), 10.0);
  EXPECT_TRUE(std::isnan(quantileNearest({}, 0.5)));
}

// Against the definitions written on a sorted copy, on random samples of every size 1..60 with
// ties: the selection gives the same bits as sorting.
TEST(OrderStatistics, SelectionAgreesWithSortedDefinitions) {
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> value(0, 20);
  for (std::size_t n = 1; n <= 60; ++n) {
    std::vector<double> v(n);
    for (double& x : v) x = 0.25 * value(rng);
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    const double med = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
    EXPECT_EQ(median(v), med) << n;
    EXPECT_EQ(quantileLinear(v, 0.5), med) << n;
    for (double q : {0.0, 0.1, 0.5, 0.9, 0.99, 1.0}) {
      const double h = q * static_cast<double>(n - 1);
      const std::size_t i = static_cast<std::size_t>(h);
      const double f = h - static_cast<double>(i);
      const double lin = i + 1 < n ? s[i] * (1 - f) + s[i + 1] * f : s[i];
      EXPECT_EQ(quantileLinear(v, q), lin) << n << " " << q;
      EXPECT_EQ(quantileUpper(v, q), s[std::min(n - 1, static_cast<std::size_t>(q * n))]);
      EXPECT_EQ(quantileNearest(v, q), s[std::min(n - 1, static_cast<std::size_t>(h + 0.5))]);
    }
  }
}

}  // namespace
}  // namespace esvio::core
