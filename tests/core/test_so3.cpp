#include <gtest/gtest.h>

#include <random>

#include "estimator/core/so3.h"

using namespace esvio::core;

namespace {
Vec3 randomVec(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // Draws in named locals, last argument first: the order gcc evaluated the former
  // Vec3(u(rng), u(rng), u(rng)) in (argument order is unspecified: clang goes left to right),
  // so the data stay gcc's on every compiler.
  const double z = u(rng), y = u(rng), x = u(rng);
  return scale * Vec3(x, y, z);
}
}  // namespace

TEST(SO3, ExpMatchesEigenAngleAxis) {
  std::mt19937 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Vec3 phi = randomVec(rng, 3.0);
    const Mat3 ref = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    EXPECT_LT((expSO3(phi) - ref).norm(), 1e-12);
    EXPECT_LT((expQuat(phi).toRotationMatrix() - ref).norm(), 1e-12);
  }
}

TEST(SO3, LogInvertsExpIncludingSmallAndNearPi) {
  std::mt19937 rng(2);
  for (double scale : {1e-9, 1e-5, 0.3, 2.0}) {
    for (int i = 0; i < 100; ++i) {
      Vec3 phi = randomVec(rng, scale);
      if (phi.norm() > 3.1) phi *= 3.1 / phi.norm();
      EXPECT_LT((logSO3(expSO3(phi)) - phi).norm(), 1e-10 * std::max(1.0, phi.norm()))
          << "scale " << scale;
    }
  }
  // Near pi the trace formula breaks; the quaternion path must not.
  const Vec3 axis = Vec3(1, 2, 3).normalized();
  const Vec3 phi = (M_PI - 1e-8) * axis;
  EXPECT_LT((logSO3(expSO3(phi)) - phi).norm(), 1e-7);
}

TEST(SO3, SkewAndVee) {
  const Vec3 a(0.3, -1.2, 2.0), b(-0.7, 0.1, 0.5);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((vee(skew(a)) - a).norm(), 1e-15);
}

TEST(SO3, RightJacobianMatchesNumeric) {
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    const Vec3 phi = randomVec(rng, 2.0);
    const Mat3 Jr = rightJacobianSO3(phi);
    Mat3 Jnum;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d[k] = h;
      // Exp(phi + d) = Exp(phi) Exp(Jr d)  =>  Jr d = Log(Exp(phi)^T Exp(phi + d))
      Jnum.col(k) = logSO3(expSO3(phi).transpose() * expSO3(phi + d)) / h;
    }
    EXPECT_LT((Jr - Jnum).norm(), 1e-5);
    EXPECT_LT((rightJacobianInvSO3(phi) * Jr - Mat3::Identity()).norm(), 1e-10);
    EXPECT_LT((leftJacobianSO3(phi) - expSO3(phi) * Jr).norm(), 1e-10);  // Jl = R Jr
  }
}

TEST(SO3, BoxplusBoxminusRoundTrip) {
  std::mt19937 rng(4);
  for (int i = 0; i < 100; ++i) {
    const Mat3 R = expSO3(randomVec(rng, 3.0));
    const Vec3 r = randomVec(rng, 1.0);
    EXPECT_LT((boxminus(boxplus(R, r), R) - r).norm(), 1e-10);
  }
}

TEST(SO3, OrthonormalizeProjectsToRotation) {
  Mat3 M = expSO3(Vec3(0.1, 0.2, -0.3));
  M(2, 1) += 0.01;  // like a badly-rounded calibration file
  const Mat3 R = orthonormalize(M);
  EXPECT_LT((R.transpose() * R - Mat3::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_LT((R - M).norm(), 0.011);
}

TEST(SO3, SlerpEndpointsAndMidpoint) {
  const Quat q0 = expQuat(Vec3(0.1, 0, 0));
  const Quat q1 = expQuat(Vec3(0.1, 0.8, 0));
  EXPECT_LT(q0.angularDistance(slerp(q0, q1, 0.0)), 1e-12);
  EXPECT_LT(q1.angularDistance(slerp(q0, q1, 1.0)), 1e-12);
  const Quat m = slerp(q0, q1, 0.5);
  EXPECT_NEAR(q0.angularDistance(m), q1.angularDistance(m), 1e-12);
  // Short arc also when q1 is given with the opposite sign.
  Quat q1n = q1;
  q1n.coeffs() *= -1.0;
  EXPECT_LT(m.angularDistance(slerp(q0, q1n, 0.5)), 1e-12);
  EXPECT_LT(m.angularDistance(q0.slerp(0.5, q1)), 1e-12);
}
