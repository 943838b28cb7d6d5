// Statistics, alignment and ATE: hand-computed cases and known transforms.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "estimator/eval/alignment.h"
#include "estimator/eval/ate.h"
#include "estimator/eval/evaluator.h"
#include "estimator/eval/statistics.h"
#include "tests/eval/eval_test_util.h"

namespace esvio::eval {
namespace {

using core::Mat3;
using core::Pose;
using core::Quat;
using core::Trajectory;
using core::Vec3;

constexpr double kDeg = M_PI / 180.0;

TEST(Statistics, EvoDefinitionsOnHandComputedValues) {
  const ErrorStats s = computeStats({3.0, 1.0, 4.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);           // even count: mean of the middle two
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std (numpy ddof = 0)
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.sse, 30.0);
  const ErrorStats odd = computeStats({5.0, 0.0, 1.0});
  EXPECT_DOUBLE_EQ(odd.median, 1.0);
  EXPECT_TRUE(std::isnan(computeStats({}).rmse));
}

// 4 poses, no alignment, position errors of length 1, 2, 3, 4 along different axes and
// rotation errors of 1, 2, 3, 4 degrees about different axes.
TEST(Ate, FourPosesWithKnownErrors) {
  Trajectory gt, est;
  const Vec3 offsets[4] = {{1, 0, 0}, {0, -2, 0}, {0, 0, 3}, {2.4, 0, 3.2}};  // |.| = 1,2,3,4
  const Vec3 axes[4] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), Vec3(1, 1, 1).normalized()};
  for (int i = 0; i < 4; ++i) {
    const Pose T_gt(Quat(Eigen::AngleAxisd(0.3 * i, Vec3::UnitZ())), Vec3(i, 2.0 * i, 0.5));
    const Pose T_est(T_gt.q * Quat(Eigen::AngleAxisd((i + 1) * kDeg, axes[i])),
                     T_gt.p + offsets[i]);
    gt.push_back({10.0 + i, T_gt});
    est.push_back({10.0 + i, T_est});
  }
  EvalOptions opt;
  opt.align = AlignMethod::kNone;
  const EvalResult r = evaluate(gt, est, opt);
  ASSERT_EQ(r.association.size(), 4u);
  EXPECT_NEAR(r.ate.trans.rmse, std::sqrt(7.5), 1e-12);
  EXPECT_NEAR(r.ate.trans.mean, 2.5, 1e-12);
  EXPECT_NEAR(r.ate.trans.median, 2.5, 1e-12);
  EXPECT_NEAR(r.ate.trans.std, std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(r.ate.trans.min, 1.0, 1e-12);
  EXPECT_NEAR(r.ate.trans.max, 4.0, 1e-12);
  EXPECT_NEAR(r.ate.rot.rmse, std::sqrt(7.5), 1e-9);
  EXPECT_NEAR(r.ate.rot.max, 4.0, 1e-9);
}

std::vector<Vec3> randomCloud(test::Gauss& g, int n) {
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i) {
    // Draws in named locals, last argument first: the order gcc evaluated the former
    // Vec3(3.0 * g(), 2.0 * g(), 0.5 * g()) in (argument order is unspecified: clang goes left to
    // right), so the data stay gcc's on every compiler.
    const double z = g(), y = g(), x = g();
    p.push_back(Vec3(3.0 * x, 2.0 * y, 0.5 * z));
  }
  return p;
}

TEST(Alignment, UmeyamaRecoversSe3AndSim3ExactlyWithoutNoise) {
  test::Gauss g(1);
  const std::vector<Vec3> p_E = randomCloud(g, 100);
  const Mat3 R = core::expSO3(Vec3(0.4, -1.2, 2.5));
  const Vec3 t(3.0, -7.0, 1.5);
  for (double s : {1.0, 0.37, 2.9}) {
    std::vector<Vec3> p_G;
    for (const Vec3& p : p_E) p_G.push_back(s * R * p + t);
    const Alignment a = alignUmeyama(p_E, p_G, s != 1.0);
    EXPECT_LT((a.R_EtoG - R).norm(), 1e-9);
    EXPECT_LT((a.p_EinG - t).norm(), 1e-9);
    EXPECT_NEAR(a.scale, s, 1e-9);
    EXPECT_NEAR(a.R_EtoG.determinant(), 1.0, 1e-12);
  }
}

TEST(Alignment, ReflectionIsCorrectedToAProperRotation) {
  // G = mirror image of E: the unconstrained optimum is a reflection; eq. (43) must flip it.
  test::Gauss g(2);
  const std::vector<Vec3> p_E = randomCloud(g, 50);
  std::vector<Vec3> p_G;
  for (const Vec3& p : p_E) p_G.push_back(Vec3(p.x(), p.y(), -p.z()));
  const Alignment a = alignUmeyama(p_E, p_G, false);
  EXPECT_NEAR(a.R_EtoG.determinant(), 1.0, 1e-12);
}

TEST(Alignment, PlanarMotionHasAUniqueRotationAndLinesAreDegenerate) {
  // Rank 2 (all points in a plane) is enough (Umeyama's rank m-1 case).
  test::Gauss g(3);
  std::vector<Vec3> p_E;
  for (int i = 0; i < 30; ++i) {
    const double y = g(), x = g();  // gcc's order (see randomCloud)
    p_E.push_back(Vec3(4.0 * x, 3.0 * y, 0.0));
  }
  const Mat3 R = core::expSO3(Vec3(0.2, 0.1, -0.8));
  std::vector<Vec3> p_G;
  for (const Vec3& p : p_E) p_G.push_back(R * p + Vec3(1, 2, 3));
  EXPECT_LT((alignUmeyama(p_E, p_G, false).R_EtoG - R).norm(), 1e-9);
  std::vector<Vec3> line_E, line_G;
  for (int i = 0; i < 10; ++i) {
    line_E.push_back(Vec3(i, 0, 0));
    line_G.push_back(Vec3(0, i, 0));
  }
  EXPECT_THROW(alignUmeyama(line_E, line_G, false), std::runtime_error);
}

TEST(Alignment, PosYawRecoversYawAndTranslation) {
  test::Gauss g(4);
  const std::vector<Vec3> p_E = randomCloud(g, 60);
  for (double yaw : {0.0, 0.7, -2.9, 3.1}) {
    const Mat3 Rz = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    const Vec3 t(-2.0, 5.0, 0.25);
    std::vector<Vec3> p_G;
    for (const Vec3& p : p_E) p_G.push_back(Rz * p + t);
    const Alignment a = alignPosYaw(p_E, p_G);
    EXPECT_LT((a.R_EtoG - Rz).norm(), 1e-9) << yaw;
    EXPECT_LT((a.p_EinG - t).norm(), 1e-9);
    EXPECT_EQ(a.scale, 1.0);
  }
  // With a roll in the data, posyaw keeps the rotation about z: it is the best yaw, so its
  // residual is no smaller than the full se3 one.
  const Mat3 R = core::expSO3(Vec3(0.05, 0.0, 1.0));
  std::vector<Vec3> p_G;
  for (const Vec3& p : p_E) p_G.push_back(R * p);
  const Alignment py = alignPosYaw(p_E, p_G);
  EXPECT_NEAR(py.R_EtoG(2, 2), 1.0, 1e-15);
  double res_py = 0, res_se3 = 0;
  const Alignment se3 = alignUmeyama(p_E, p_G, false);
  for (std::size_t i = 0; i < p_E.size(); ++i) {
    res_py += (py.apply(p_E[i]) - p_G[i]).squaredNorm();
    res_se3 += (se3.apply(p_E[i]) - p_G[i]).squaredNorm();
  }
  EXPECT_GT(res_py, res_se3);
  EXPECT_LT(res_se3, 1e-18);
}

// A smooth trajectory seen by an estimate living in another (similarity) frame, plus noise.
struct Pair {
  Trajectory gt, est;
  std::vector<double> pos_noise_norm, rot_noise_deg;  // the noise actually drawn
};

Pair makePair(double scale, double sigma_p, double sigma_r, std::uint64_t seed) {
  const test::SmoothMotion motion;
  test::Gauss g(seed);
  const Mat3 R_EtoG = core::expSO3(Vec3(0.1, -0.2, 1.1));
  const Vec3 p_EinG(2.0, -3.0, 0.5);
  Pair out;
  for (int k = 0; k < 3000; ++k) {
    const double t = 100.0 + 0.01 * k;
    const Pose T_gt = motion.at(t);
    // T_ItoE from T_ItoG: p_E = R_EtoG^T (p_G - p_EinG) / s, R_ItoE = R_EtoG^T R_ItoG.
    const Vec3 n_p = g.vec3(sigma_p);
    const Vec3 n_r = g.vec3(sigma_r);
    const Vec3 p_E = R_EtoG.transpose() * (T_gt.p - p_EinG) / scale + n_p;
    const Mat3 R_E = R_EtoG.transpose() * T_gt.R() * core::expSO3(n_r);
    out.gt.push_back({t, T_gt});
    out.est.push_back({t, Pose(R_E, p_E)});
    out.pos_noise_norm.push_back(n_p.norm() * scale);  // in G units after the exact similarity
    out.rot_noise_deg.push_back(n_r.norm() / kDeg);
  }
  return out;
}

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

TEST(Ate, KnownSim3NoiseFreeRecoversTransformAndZeroError) {
  const Pair p = makePair(0.8, 0.0, 0.0, 5);
  EvalOptions opt;
  opt.align = AlignMethod::kSim3;
  const EvalResult r = evaluate(p.gt, p.est, opt);
  EXPECT_LT((r.alignment.R_EtoG - core::expSO3(Vec3(0.1, -0.2, 1.1))).norm(), 1e-9);
  EXPECT_LT((r.alignment.p_EinG - Vec3(2.0, -3.0, 0.5)).norm(), 1e-9);
  EXPECT_NEAR(r.alignment.scale, 0.8, 1e-9);
  EXPECT_LT(r.ate.trans.max, 1e-9);
  EXPECT_LT(r.ate.rot.max, 1e-6);
}

TEST(Ate, RotationNoiseOnlyGivesExactlyTheNoiseAngles) {
  // Positions exact -> alignment exact -> rotation ATE = drawn noise angles, pose by pose.
  const Pair p = makePair(1.0, 0.0, 0.5 * kDeg, 6);
  const EvalResult r = evaluate(p.gt, p.est);  // se3
  ASSERT_EQ(r.ate.rot_err_deg.size(), p.rot_noise_deg.size());
  for (std::size_t i = 0; i < p.rot_noise_deg.size(); ++i)
    ASSERT_NEAR(r.ate.rot_err_deg[i], p.rot_noise_deg[i], 1e-7);
  EXPECT_NEAR(r.ate.rot.rmse, rms(p.rot_noise_deg), 1e-8);
  EXPECT_LT(r.ate.trans.max, 1e-9);
}

TEST(Ate, Sim3WithPositionNoiseMatchesTheNoiseRms) {
  // Least squares fits the 7 similarity parameters to 3n = 9000 noisy coordinates: the residual
  // RMS is the noise RMS up to ~(1 - 7/9000)^(1/2), and never above the residual of the true
  // transform (which is exactly the scaled noise).
  const Pair p = makePair(1.7, 0.02, 0.0, 7);
  EvalOptions opt;
  opt.align = AlignMethod::kSim3;
  const EvalResult r = evaluate(p.gt, p.est, opt);
  const double noise_rms = rms(p.pos_noise_norm);
  EXPECT_LE(r.ate.trans.rmse, noise_rms);
  EXPECT_NEAR(r.ate.trans.rmse / noise_rms, 1.0, 2e-3);
  EXPECT_NEAR(r.alignment.scale, 1.7, 1e-3);
  EXPECT_NEAR(noise_rms, 0.02 * 1.7 * std::sqrt(3.0), 0.02 * 1.7 * std::sqrt(3.0) * 0.03);
}

TEST(Ate, MinimumMatchesAndNoOverlapAreErrors) {
  const Pair p = makePair(1.0, 0.0, 0.0, 8);
  Trajectory late = p.est;
  for (auto& s : late) s.t += 1000.0;
  EXPECT_THROW(evaluate(p.gt, late), EvalError);
  Trajectory two(p.est.begin(), p.est.begin() + 2);
  EXPECT_THROW(evaluate(p.gt, two), EvalError);
}

TEST(EvalOptions, ValidateNamesTheNestedField) {
  EXPECT_EQ(EvalOptions().validate(), "");
  EvalOptions o;
  o.association.max_diff = -0.1;
  EXPECT_EQ(o.validate(), "association.max_diff: must be finite and >= 0");
  o = EvalOptions();
  o.rpe.rel_dist_tol = 0.0;
  EXPECT_EQ(o.validate(), "rpe.rel_dist_tol: must be > 0");
  o = EvalOptions();
  o.min_matches = 2;
  EXPECT_EQ(o.validate(), "min_matches: must be >= 3 (alignment needs 3 points)");
  // evaluate() refuses them with the struct's name in front.
  const Pair p = makePair(1.0, 0.0, 0.0, 8);
  try {
    evaluate(p.gt, p.est, o);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "EvalOptions.min_matches: must be >= 3 (alignment needs 3 points)");
  }
}

}  // namespace
}  // namespace esvio::eval
