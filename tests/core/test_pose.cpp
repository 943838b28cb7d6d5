#include <gtest/gtest.h>

#include <random>

#include "estimator/core/pose.h"

using namespace esvio::core;

namespace {
Vec6 randomTwist(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vec6 xi;
  for (int i = 0; i < 6; ++i) xi[i] = 2.0 * u(rng);
  return xi;
}
}  // namespace

TEST(Pose, ComposeInverseAndMatrixAgree) {
  std::mt19937 rng(5);
  for (int i = 0; i < 50; ++i) {
    const Pose A = expSE3(randomTwist(rng)), B = expSE3(randomTwist(rng));
    EXPECT_LT(((A * B).matrix() - A.matrix() * B.matrix()).norm(), 1e-12);
    EXPECT_LT(((A * A.inverse()).matrix() - Mat4::Identity()).norm(), 1e-12);
    const Vec3 x(0.3, -2.0, 1.0);
    EXPECT_LT((A * x - (A.matrix() * x.homogeneous()).head<3>()).norm(), 1e-12);
    EXPECT_LT((Pose::fromMatrix(A.matrix()).matrix() - A.matrix()).norm(), 1e-12);
  }
}

TEST(Pose, LogInvertsExpSE3) {
  std::mt19937 rng(6);
  for (int i = 0; i < 100; ++i) {
    Vec6 xi = randomTwist(rng);
    if (xi.tail<3>().norm() > 3.0) xi.tail<3>() *= 3.0 / xi.tail<3>().norm();
    EXPECT_LT((logSE3(expSE3(xi)) - xi).norm(), 1e-9);
  }
}

TEST(Pose, ExpSE3MatchesMatrixExponentialSeries) {
  // exp of the 4x4 twist matrix by a long Taylor series, independent of the closed form.
  Vec6 xi;
  xi << 0.5, -0.2, 1.0, 0.3, -0.4, 0.2;
  Mat4 X = Mat4::Zero();
  X.block<3, 3>(0, 0) = skew(xi.tail<3>());
  X.block<3, 1>(0, 3) = xi.head<3>();
  Mat4 sum = Mat4::Identity(), term = Mat4::Identity();
  for (int k = 1; k < 30; ++k) {
    term = term * X / k;
    sum += term;
  }
  EXPECT_LT((expSE3(xi).matrix() - sum).norm(), 1e-12);
}

TEST(Pose, InterpolateAtIsExactOnSamplesAndGeodesicBetween) {
  Trajectory traj;
  const Pose T0(expQuat(Vec3(0, 0, 0.2)), Vec3(0, 0, 0));
  const Pose T1(expQuat(Vec3(0, 0, 0.6)), Vec3(2, 0, 0));
  traj.push_back({1.0, T0});
  traj.push_back({2.0, T1});
  Pose out;
  ASSERT_TRUE(interpolateAt(traj, 1.0, &out));
  EXPECT_LT((out.matrix() - T0.matrix()).norm(), 1e-12);
  ASSERT_TRUE(interpolateAt(traj, 1.25, &out));
  EXPECT_NEAR(out.p.x(), 0.5, 1e-12);
  EXPECT_NEAR(logSO3(out.R()).z(), 0.3, 1e-12);
  EXPECT_FALSE(interpolateAt(traj, 0.99, &out));
  EXPECT_FALSE(interpolateAt(traj, 2.01, &out));
  EXPECT_FALSE(interpolateAt(Trajectory{}, 1.0, &out));
}
