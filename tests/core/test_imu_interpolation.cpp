// core/imu_interpolation.h: the one IMU interpolation of the propagator, the dynamic initialiser
// and the front-end's gyro prediction. Exact values on hand-made streams.
#include "estimator/core/imu_interpolation.h"

#include <gtest/gtest.h>

#include <deque>
#include <vector>

using namespace esvio;
using core::ImuSample;
using core::Vec3;

namespace {

ImuSample sample(double t, double w, double a) {
  ImuSample m;
  m.t = t;
  m.w = Vec3(w, -w, 2 * w);
  m.a = Vec3(a, 0.0, 9.81);
  return m;
}

// Samples every 0.01 s on [0, 0.1] with w = 10 t, a = 1 - t, then a dropout to 0.4.
std::deque<ImuSample> stream() {
  std::deque<ImuSample> buf;
  for (int i = 0; i <= 10; ++i) buf.push_back(sample(0.01 * i, 0.1 * i, 1.0 - 0.01 * i));
  buf.push_back(sample(0.4, 4.0, 0.6));
  buf.push_back(sample(0.41, 4.1, 0.59));
  return buf;
}

}  // namespace

TEST(ImuInterpolation, LinearBetweenSamplesExactAtSamples) {
  const ImuSample a = sample(1.0, 2.0, 3.0), b = sample(1.5, 4.0, 2.0);
  const ImuSample m = core::interpolateImu(a, b, 1.125);
  EXPECT_EQ(m.t, 1.125);
  EXPECT_DOUBLE_EQ(m.w.x(), 2.5);
  EXPECT_DOUBLE_EQ(m.w.z(), 5.0);
  EXPECT_DOUBLE_EQ(m.a.x(), 2.75);
  EXPECT_EQ(core::interpolateImu(a, b, 1.5).w, b.w);  // u = 1: b exactly
  EXPECT_EQ(core::interpolateImu(a, b, 1.0).a, a.a);  // u = 0: a exactly

  const std::deque<ImuSample> buf = stream();
  ImuSample out;
  ASSERT_TRUE(core::imuAt(buf, 0.035, 0.0, &out));
  EXPECT_NEAR(out.w.x(), 0.35, 1e-15);
  EXPECT_NEAR(out.a.x(), 0.965, 1e-15);
  ASSERT_TRUE(core::imuAt(buf, 0.05, 0.0, &out));  // on a sample: that sample
  EXPECT_EQ(out.w, buf[5].w);
}

TEST(ImuInterpolation, HoldsTheEndsOnlyWithinTheBound) {
  const std::deque<ImuSample> buf = stream();
  ImuSample out;
  EXPECT_FALSE(core::imuAt({}, 0.0, 1.0, &out));
  ASSERT_TRUE(core::imuAt(buf, -0.015, 0.02, &out));
  EXPECT_EQ(out.t, -0.015);
  EXPECT_EQ(out.w, buf.front().w);
  EXPECT_FALSE(core::imuAt(buf, -0.025, 0.02, &out));
  ASSERT_TRUE(core::imuAt(buf, 0.42, 0.02, &out));
  EXPECT_EQ(out.a, buf.back().a);
  EXPECT_FALSE(core::imuAt(buf, 0.435, 0.02, &out));
}

TEST(ImuInterpolation, GapsAreMeasuredOnTheBracketingSamples) {
  const std::deque<ImuSample> buf = stream();
  EXPECT_EQ(core::largestImuGap({}, 0.0, 1.0), 0.0);
  EXPECT_NEAR(core::largestImuGap(buf, 0.0, 0.1), 0.01, 1e-15);
  EXPECT_NEAR(core::largestImuGap(buf, 0.05, 0.405), 0.3, 1e-15);
  // Both ends inside the dropout: the interval that holds them counts.
  EXPECT_NEAR(core::largestImuGap(buf, 0.2, 0.25), 0.3, 1e-15);
  EXPECT_NEAR(core::largestImuGap(buf, 0.2, 0.2), 0.3, 1e-15);
}

TEST(ImuInterpolation, CollectsTheSpanOrSaysWhyNot) {
  const std::deque<ImuSample> buf = stream();
  std::vector<ImuSample> seq;
  ASSERT_EQ(core::collectImu(buf, 0.015, 0.052, 0.02, 0.1, &seq), core::ImuSpan::kOk);
  // 0.015 (interpolated), 0.02, 0.03, 0.04, 0.05, 0.052 (interpolated).
  ASSERT_EQ(seq.size(), 6u);
  EXPECT_EQ(seq.front().t, 0.015);
  EXPECT_NEAR(seq.front().w.x(), 0.15, 1e-15);
  EXPECT_EQ(seq[1].t, buf[2].t);
  EXPECT_EQ(seq.back().t, 0.052);
  // t0 on a sample: that sample once; t0 == t1: one sample.
  ASSERT_EQ(core::collectImu(buf, 0.02, 0.04, 0.02, 0.1, &seq), core::ImuSpan::kOk);
  ASSERT_EQ(seq.size(), 3u);
  EXPECT_EQ(seq[1].t, buf[3].t);
  ASSERT_EQ(core::collectImu(buf, 0.02, 0.02, 0.02, 0.1, &seq), core::ImuSpan::kOk);
  EXPECT_EQ(seq.size(), 1u);
  // Across the dropout: refused, even when the interpolated ends would be close together.
  EXPECT_EQ(core::collectImu(buf, 0.05, 0.405, 0.02, 0.1, &seq), core::ImuSpan::kGap);
  EXPECT_TRUE(seq.empty());
  EXPECT_EQ(core::collectImu(buf, 0.2, 0.21, 0.02, 0.1, &seq), core::ImuSpan::kGap);
  EXPECT_EQ(core::collectImu(buf, 0.05, 0.405, 0.02, 0.5, &seq), core::ImuSpan::kOk);
  EXPECT_EQ(core::collectImu(buf, -0.05, 0.05, 0.02, 0.1, &seq), core::ImuSpan::kNotCovered);
  EXPECT_EQ(core::collectImu(buf, 0.405, 0.45, 0.02, 0.1, &seq), core::ImuSpan::kNotCovered);
  EXPECT_TRUE(seq.empty());
}
