// Timestamp association against a literal re-implementation of evo's rule
// (evo.core.sync.associate_trajectories + matching_time_indices, SyncMethod.nearest_time).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "estimator/eval/association.h"
#include "tests/eval/eval_test_util.h"

namespace esvio::eval {
namespace {

// Brute force, line by line as evo: short = fewer poses (estimate on ties), long stamps shifted
// by +offset (estimate longer) or -offset (ground truth longer), numpy argmin = first minimum.
std::vector<std::pair<std::size_t, std::size_t>> evoBruteForce(const std::vector<double>& t_ref,
                                                               const std::vector<double>& t_est,
                                                               double max_diff, double offset_2) {
  const bool snd_longer = t_est.size() > t_ref.size();
  const auto& t_short = snd_longer ? t_ref : t_est;
  std::vector<double> stamps_2 = snd_longer ? t_est : t_ref;
  for (double& s : stamps_2) s += snd_longer ? offset_2 : -offset_2;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  // (ref index, est index)
  for (std::size_t i = 0; i < t_short.size(); ++i) {
    std::vector<double> diffs(stamps_2.size());
    for (std::size_t j = 0; j < stamps_2.size(); ++j) diffs[j] = std::abs(stamps_2[j] - t_short[i]);
    std::size_t argmin = 0;
    for (std::size_t j = 1; j < diffs.size(); ++j)
      if (diffs[j] < diffs[argmin]) argmin = j;
    if (diffs[argmin] <= max_diff)
      pairs.emplace_back(snd_longer ? i : argmin, snd_longer ? argmin : i);
  }
  return pairs;
}

std::vector<std::pair<std::size_t, std::size_t>> pairsOf(const Association& a) {
  std::vector<std::pair<std::size_t, std::size_t>> p;
  for (std::size_t k = 0; k < a.size(); ++k) p.emplace_back(a.gt_index[k], a.est_index[k]);
  return p;
}

// Stamps at `rate` Hz from t0 with uniform jitter and a fraction of samples dropped.
std::vector<double> jitteredStamps(test::Gauss& g, double t0, double rate, std::size_t n,
                                   double jitter, double drop_prob) {
  std::vector<double> t;
  for (std::size_t k = 0; k < n; ++k) {
    if (g.uniform() < drop_prob) continue;
    t.push_back(t0 + static_cast<double>(k) / rate + jitter * (2.0 * g.uniform() - 1.0));
  }
  return t;
}

TEST(Association, MatchesEvoBruteForceOnJitteredAndMissingStamps) {
  test::Gauss g(42);
  std::size_t total_checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const double t0 = 1.5e9 + trial;  // large unix stamps, as real files have
    // Alternate which side is longer, rates that are and are not multiples, offsets, drops.
    const double rate_gt = (trial % 3 == 0) ? 200.0 : 100.0;
    const double rate_est = (trial % 2 == 0) ? 30.0 : 250.0;
    const auto t_gt = jitteredStamps(g, t0, rate_gt, 400 + trial, 0.002, 0.1);
    const auto t_est = jitteredStamps(g, t0 + 0.003 * (trial % 5), rate_est, 300, 0.004, 0.2);
    AssociationOptions opt;
    opt.max_diff = (trial % 4 == 0) ? 0.01 : 0.003;
    opt.offset = (trial % 5 == 0) ? 0.0 : -0.004 * (trial % 3);
    const Association a = associateStamps(t_gt, t_est, opt);
    const auto expected = evoBruteForce(t_gt, t_est, opt.max_diff, opt.offset);
    ASSERT_EQ(pairsOf(a), expected) << "trial " << trial;
    EXPECT_EQ(a.est_is_short, !(t_est.size() > t_gt.size()));
    total_checked += expected.size();
  }
  EXPECT_GT(total_checked, 3000u);
}

TEST(Association, TiesTakeTheFirstIndexAndLongPosesCanRepeat) {
  // Binary-exact stamps: 0.5 lies exactly between 0.25 and 0.75.
  const std::vector<double> t_gt = {0.0, 0.25, 0.75, 1.0, 1.0, 2.0};  // duplicate 1.0
  const std::vector<double> t_est = {0.5, 1.0, 1.125};
  AssociationOptions opt;
  opt.max_diff = 0.25;
  const Association a = associateStamps(t_gt, t_est, opt);
  // est is short (3 < 6): 0.5 -> tie between gt 1 and 2 -> 1; 1.0 -> first of the duplicates (3);
  // 1.125 -> 3 again (|1.0 - 1.125| < |2 - 1.125|): gt pose 3 is used twice, like evo.
  const std::vector<std::pair<std::size_t, std::size_t>> expected = {{1, 0}, {3, 1}, {3, 2}};
  EXPECT_EQ(pairsOf(a), expected);
  EXPECT_EQ(pairsOf(a), evoBruteForce(t_gt, t_est, opt.max_diff, 0.0));
}

TEST(Association, MaxDiffIsInclusiveAndOffsetShiftsTheEstimate) {
  const std::vector<double> t_gt = {0.0, 1.0, 2.0, 3.0};
  const std::vector<double> t_est = {10.25, 11.5, 12.0};
  AssociationOptions opt;
  opt.max_diff = 0.25;
  opt.offset = -10.0;  // est stamps + offset -> 0.25, 1.5, 2.0
  // gt is longer: gt stamps get -offset (+10) -> 10, 11, 12, 13 compared with est stamps.
  const Association a = associateStamps(t_gt, t_est, opt);
  const std::vector<std::pair<std::size_t, std::size_t>> expected = {{0, 0}, {2, 2}};
  EXPECT_EQ(pairsOf(a), expected);  // 0.25 == max_diff is kept; 11.5 is 0.5 from both
  EXPECT_EQ(pairsOf(a), evoBruteForce(t_gt, t_est, opt.max_diff, opt.offset));
}

TEST(Association, EqualCountsIterateTheEstimateAndUnsortedInputsUseTheScan) {
  test::Gauss g(7);
  std::vector<double> t_gt, t_est;
  for (int k = 0; k < 200; ++k) {
    t_gt.push_back(0.01 * k + 0.003 * g.uniform());
    t_est.push_back(0.01 * k + 0.006 * g.uniform());
  }
  std::swap(t_est[10], t_est[150]);  // unsorted estimate
  std::swap(t_gt[3], t_gt[100]);     // unsorted long side -> brute-force path
  AssociationOptions opt;
  opt.max_diff = 0.002;
  const Association a = associateStamps(t_gt, t_est, opt);
  EXPECT_TRUE(a.est_is_short);
  EXPECT_EQ(pairsOf(a), evoBruteForce(t_gt, t_est, opt.max_diff, 0.0));
  EXPECT_GT(a.size(), 20u);
}

TEST(Association, NoOverlapGivesNoMatchesAndBadOptionsThrow) {
  const std::vector<double> t_gt = {0.0, 0.1, 0.2};
  const std::vector<double> t_est = {5.0, 5.1};
  EXPECT_EQ(associateStamps(t_gt, t_est).size(), 0u);
  AssociationOptions bad;
  bad.max_diff = -1.0;
  EXPECT_EQ(bad.validate(), "max_diff: must be finite and >= 0");
  EXPECT_THROW(associateStamps(t_gt, t_est, bad), std::invalid_argument);
  bad = AssociationOptions();
  bad.offset = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(bad.validate(), "offset: must be finite");
  EXPECT_EQ(AssociationOptions().validate(), "");
}

}  // namespace
}  // namespace esvio::eval
