// core/umeyama.h: exact recovery of a similarity, the reflection case, and the degenerate inputs
// (eval's alignment tests check the numbers against evo on trajectories).
#include "estimator/core/umeyama.h"

#include <gtest/gtest.h>

#include <vector>

using namespace esvio;
using core::Mat3;
using core::Vec3;

TEST(Umeyama, RecoversASimilarityExactlyFromThreePoints) {
  const Mat3 R = core::expSO3(Vec3(0.3, -0.2, 1.1));
  const Vec3 t(1.0, -2.0, 0.5);
  const std::vector<Vec3> x = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 2, 0.5)};
  for (const bool with_scale : {false, true}) {
    const double c = with_scale ? 1.7 : 1.0;
    std::vector<Vec3> y;
    for (const Vec3& p : x) y.push_back(c * (R * p) + t);
    core::Similarity s;
    ASSERT_EQ(core::umeyama(x.data(), y.data(), x.size(), with_scale, &s),
              core::UmeyamaResult::kOk);
    EXPECT_LT((s.R - R).norm(), 1e-12);
    EXPECT_LT((s.t - t).norm(), 1e-12);
    EXPECT_NEAR(s.scale, c, 1e-12);
    EXPECT_NEAR(s.R.determinant(), 1.0, 1e-12);
  }
}

TEST(Umeyama, MirroredPointsGiveTheBestProperRotation) {
  // y = mirror image of x in the z = 0 plane (with depth): no rotation maps it exactly; the result
  // must still be a rotation (eq. 43), not the reflection.
  const std::vector<Vec3> x = {Vec3(0, 0, 1), Vec3(1, 0, 2), Vec3(0, 1, 3), Vec3(1, 1, 0.5)};
  std::vector<Vec3> y;
  for (const Vec3& p : x) y.push_back(Vec3(p.x(), p.y(), -p.z()));
  core::Similarity s;
  ASSERT_EQ(core::umeyama(x.data(), y.data(), x.size(), false, &s), core::UmeyamaResult::kOk);
  EXPECT_NEAR(s.R.determinant(), 1.0, 1e-12);
  EXPECT_LT((s.R * s.R.transpose() - Mat3::Identity()).norm(), 1e-12);
}

TEST(Umeyama, RefusesDegenerateInput) {
  const std::vector<Vec3> line = {Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(2, 2, 2)};
  core::Similarity s;
  s.scale = 42.0;
  EXPECT_EQ(core::umeyama(line.data(), line.data(), line.size(), false, &s),
            core::UmeyamaResult::kRankDeficient);
  EXPECT_EQ(s.scale, 42.0);  // untouched
  const std::vector<Vec3> one = {Vec3(1, 2, 3)};
  EXPECT_EQ(core::umeyama(one.data(), one.data(), 1, false, &s),
            core::UmeyamaResult::kRankDeficient);
  // Zero spread of x with a rank-2 cross-covariance cannot happen (Sigma = 0 then), so kZeroSpread
  // is the guard for round-off only; a tiny but non-zero spread still gives the scale.
  const std::vector<Vec3> x = {Vec3(0, 0, 0), Vec3(1e-6, 0, 0), Vec3(0, 1e-6, 0)};
  const std::vector<Vec3> y = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  ASSERT_EQ(core::umeyama(x.data(), y.data(), 3, true, &s), core::UmeyamaResult::kOk);
  EXPECT_NEAR(s.scale, 1e6, 1e-3);
}
