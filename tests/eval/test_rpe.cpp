// RPE (ov_eval's segment rule) on trajectories with a known, constant drift.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "estimator/eval/evaluator.h"
#include "estimator/eval/rpe.h"

namespace esvio::eval {
namespace {

using core::Mat3;
using core::Pose;
using core::Quat;
using core::Trajectory;
using core::Vec3;

constexpr double kDeg = M_PI / 180.0;

// Straight line along a fixed direction at 1 m/s sampled at 100 Hz: 1 cm steps, so every segment
// length that is a multiple of 1 cm ends exactly on a sample.
Trajectory straightLine(int n, const Mat3& R_ItoG) {
  Trajectory traj;
  const Vec3 dir = Vec3(1.0, 2.0, 0.5).normalized();
  for (int k = 0; k < n; ++k) traj.push_back({0.01 * k, Pose(R_ItoG, 0.01 * k * dir)});
  return traj;
}

TEST(Rpe, SegmentEndRuleIsOvEvals) {
  // Distances 0, 1, 2, ... 10 with a stationary stretch (3 repeated) and a gap after 7.
  const std::vector<double> d = {0, 1, 2, 3, 3, 3, 4, 7, 8, 9, 10};
  const std::vector<long> ends = segmentEndIndices(d, 3.0, 0.5);
  // start 0 (d=0): first index with d == 3 is 3; start 1 (d=1): target 4 -> 6; starts 2..5:
  // nearest sample 1.0 away > 0.5 -> none; start 6 (d=4): target 7 -> 7; start 7 (d=7) -> 10;
  // starts 8..10: target beyond the end, 1.0 or more short -> none.
  const std::vector<long> expected = {3, 6, -1, -1, -1, -1, 7, 10, -1, -1, -1};
  EXPECT_EQ(ends, expected);
  // Ties: target exactly between two samples -> the first one (strict improvement in ov_eval).
  EXPECT_EQ(segmentEndIndices({0, 1, 2}, 1.5, 0.6)[0], 1);
}

TEST(Rpe, ConstantScaleDriftGivesErrorProportionalToSegmentLength) {
  const Trajectory gt = straightLine(1201, core::expSO3(Vec3(0.3, -0.4, 1.0)));
  Trajectory est = gt;
  const double k = 0.02;  // 2 % scale drift: est moves 1.02 m per true metre
  for (auto& s : est) s.T.p *= 1.0 + k;
  EvalOptions opt;
  opt.align = AlignMethod::kNone;  // a line is degenerate for Umeyama anyway
  opt.rpe.segments_m = {1.0, 2.0, 5.0};
  const EvalResult r = evaluate(gt, est, opt);
  ASSERT_EQ(r.rpe.size(), 3u);
  for (const RpeSegment& seg : r.rpe) {
    // Starts 0 .. 1200 - 100 L have an end exactly L further: error k L. The next starts end at
    // the last sample, less than tol = min(0.5, 0.1 L) short of L: 100 tol - 1 more segments
    // with error k (d_j - d_i).
    const int exact = 1201 - static_cast<int>(std::lround(100 * seg.length_m));
    const double tol = std::min(0.5, 0.1 * seg.length_m);
    EXPECT_NEAR(static_cast<double>(seg.trans.count), exact + 100 * tol - 1, 1.0) << seg.length_m;
    int n_exact = 0;
    for (std::size_t i = 0; i < seg.trans_err_m.size(); ++i) {
      const double d = 0.01 * static_cast<double>(seg.end_index[i] - seg.start_index[i]);
      ASSERT_NEAR(seg.trans_err_m[i], k * d, 1e-9);
      if (std::abs(seg.trans_err_m[i] - k * seg.length_m) < 1e-9) ++n_exact;
    }
    EXPECT_EQ(n_exact, exact);
    EXPECT_NEAR(seg.trans.median, k * seg.length_m, 1e-9) << seg.length_m;
    EXPECT_NEAR(seg.trans.max, k * seg.length_m, 1e-9);
    EXPECT_LT(seg.rot.max, 1e-6);
  }
}

TEST(Rpe, ConstantGyroDriftGivesErrorProportionalToSegmentDuration) {
  // Estimate yaws away at a constant 2 deg/s about an arbitrary body axis: over a segment of L m
  // at 1 m/s the relative rotation error is exactly 2 * L degrees.
  const Mat3 R0 = core::expSO3(Vec3(0.1, 0.2, 0.3));
  const Trajectory gt = straightLine(1001, R0);
  Trajectory est = gt;
  const Vec3 axis = Vec3(0.0, 0.6, 0.8);
  for (auto& s : est) s.T = Pose(Mat3(R0 * core::expSO3(axis * (2.0 * kDeg * s.t))), s.T.p);
  EvalOptions opt;
  opt.align = AlignMethod::kNone;
  opt.rpe.segments_m = {1.0, 3.0};
  const EvalResult r = evaluate(gt, est, opt);
  for (const RpeSegment& seg : r.rpe) {
    EXPECT_GT(seg.rot.count, 600u);
    // Each error is 2 deg/s times the segment's duration (L for all but the last starts).
    for (std::size_t i = 0; i < seg.rot_err_deg.size(); ++i) {
      const double dt = 0.01 * static_cast<double>(seg.end_index[i] - seg.start_index[i]);
      ASSERT_NEAR(seg.rot_err_deg[i], 2.0 * dt, 1e-6);
    }
    EXPECT_NEAR(seg.rot.median, 2.0 * seg.length_m, 1e-6);
    EXPECT_NEAR(seg.rot.max, 2.0 * seg.length_m, 1e-6);
  }
}

TEST(Rpe, RigidAlignmentDoesNotChangeRpe) {
  // A rigid frame change of the estimate cancels in T_k^-1 T_j.
  Trajectory gt, est;
  const Pose T_EtoG(core::expSO3(Vec3(0.3, 0.2, -1.0)), Vec3(4, -2, 1));
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.01 * k;
    const Pose T(core::expSO3(Vec3(0.1 * std::sin(t), 0.2 * t, 0.05)),
                 Vec3(3 * std::sin(0.5 * t), 2 * std::cos(0.3 * t), 0.1 * t));
    const Pose drift(core::expSO3(Vec3(0, 0, 0.001 * t)), Vec3(0.002 * t, 0, 0));
    gt.push_back({t, T});
    est.push_back({t, T_EtoG.inverse() * drift * T});
  }
  EvalOptions none, se3;
  none.align = AlignMethod::kNone;
  none.rpe.segments_m = se3.rpe.segments_m = {1.0, 2.0};
  Trajectory est_in_G = est;
  for (auto& s : est_in_G) s.T = T_EtoG * s.T;
  const EvalResult a = evaluate(gt, est_in_G, none);
  const EvalResult b = evaluate(gt, est, se3);
  for (std::size_t i = 0; i < a.rpe.size(); ++i) {
    EXPECT_EQ(a.rpe[i].trans.count, b.rpe[i].trans.count);
    EXPECT_NEAR(a.rpe[i].trans.rmse, b.rpe[i].trans.rmse, 1e-9);
    EXPECT_NEAR(a.rpe[i].rot.rmse, b.rpe[i].rot.rmse, 1e-7);
    EXPECT_GT(a.rpe[i].trans.rmse, 1e-4);
  }
}

TEST(Rpe, ToleranceIsOvEvalsForLongSegmentsAndRelativeForShortOnes) {
  const RpeOptions opt;
  EXPECT_EQ(segmentTolerance(opt, 8.0), 0.5);  // ov_eval: 0.5 m for its 8..40 m
  EXPECT_EQ(segmentTolerance(opt, 40.0), 0.5);
  EXPECT_DOUBLE_EQ(segmentTolerance(opt, 1.0), 0.1);
  // A 0.25 m segment on a 1 m line sampled every 1 cm: ov_eval's 0.5 m would accept the final
  // zero-length "segments"; 0.025 m accepts the 76 exact ends and those 1 or 2 cm short.
  std::vector<double> d;
  for (int i = 0; i <= 100; ++i) d.push_back(0.01 * i);
  const auto loose = segmentEndIndices(d, 0.25, 0.5);
  const auto tight = segmentEndIndices(d, 0.25, segmentTolerance(opt, 0.25));
  EXPECT_EQ(loose[100], 100);  // start == end
  EXPECT_EQ(std::count_if(tight.begin(), tight.end(), [](long e) { return e >= 0; }), 78);
}

TEST(Rpe, DefaultSegmentsScaleWithPathLength) {
  EXPECT_EQ(defaultSegments(500.0), (std::vector<double>{8, 16, 24, 32, 40}));
  EXPECT_EQ(defaultSegments(12.0), (std::vector<double>{1, 2, 3, 4, 5}));
  EXPECT_EQ(defaultSegments(45.0), (std::vector<double>{2, 4, 6, 8, 10}));
  EXPECT_EQ(defaultSegments(60.0), (std::vector<double>{5, 10, 15, 20, 25}));
  const std::vector<double> small = defaultSegments(3.0);
  EXPECT_NEAR(small[0], 0.2, 1e-15);
  RpeOptions bad;
  bad.segments_m = {1.0, -2.0};
  EXPECT_EQ(bad.validate(), "segments_m[1]: must be finite and > 0");
  EXPECT_THROW(computeRpe({}, {}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace esvio::eval
