// Real ground-truth trajectories (../shared/data/trajectories, skipped when absent): an estimate
// made from them by a known Sim(3) and seeded noise must give back the transform and the noise.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "estimator/eval/evaluator.h"
#include "estimator/io/trajectory_io.h"
#include "tests/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace esvio::eval {
namespace {

using core::Mat3;
using core::Pose;
using core::Trajectory;
using core::Vec3;

struct Synth {
  Trajectory est;
  double noise_rms = 0.0;  ///< RMS of |noise| in ground-truth units
};

// Every second ground-truth pose, stamps jittered by up to +-1 ms (still nearest to its own pose
// at 200 Hz / 10 Hz), mapped into a frame E with x_G = s R x_E + t, plus position noise.
Synth makeEstimate(const Trajectory& gt, double s, const Mat3& R, const Vec3& t, double sigma,
                   std::uint64_t seed) {
  test::Gauss g(seed);
  Synth out;
  double sum_sq = 0.0;
  for (std::size_t k = 0; k < gt.size(); k += 2) {
    const Pose& T = gt[k].T;
    const Vec3 n = g.vec3(sigma);
    const Vec3 p_E = R.transpose() * (T.p - t) / s + n / s;  // noise of sigma in G units
    sum_sq += n.squaredNorm();
    out.est.push_back({gt[k].t + 0.001 * (2.0 * g.uniform() - 1.0),
                       Pose(Mat3(R.transpose() * T.R()), p_E)});
  }
  out.noise_rms = std::sqrt(sum_sq / static_cast<double>(out.est.size()));
  return out;
}

class RealTrajectory : public ::testing::TestWithParam<std::string> {};

TEST_P(RealTrajectory, Sim3WithSeededNoiseGivesNoiseRms) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no ../shared/data";
  const auto path = test::sharedData() / "trajectories" / GetParam();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " absent";
  const Trajectory gt = io::readTrajectory(path.string());
  ASSERT_GT(gt.size(), 1000u);

  const double s = 1.37;
  const Mat3 R = core::expSO3(Vec3(0.2, -0.5, 2.0));
  const Vec3 t(10.0, -4.0, 2.5);
  const double sigma = 0.01;  // 1 cm per axis
  const Synth syn = makeEstimate(gt, s, R, t, sigma, 99);

  EvalOptions opt;
  opt.align = AlignMethod::kSim3;
  opt.auto_segments = true;
  const EvalResult r = evaluate(gt, syn.est, opt);
  EXPECT_EQ(r.association.size(), syn.est.size());  // every estimate finds its own pose
  EXPECT_LE(r.ate.trans.rmse, syn.noise_rms * (1.0 + 1e-12));  // least squares <= true transform
  EXPECT_NEAR(r.ate.trans.rmse / syn.noise_rms, 1.0, 5e-3);
  EXPECT_NEAR(r.alignment.scale, s, 0.01 * s);
  const double rot_err = core::logSO3(Mat3(r.alignment.R_EtoG.transpose() * R)).norm();
  EXPECT_LT(rot_err, 5e-3);
  // Orientations are noise-free: the rotation ATE is the alignment's rotation error, pose by pose.
  EXPECT_NEAR(r.ate.rot.max, rot_err * 180.0 / M_PI, 1e-6);
  EXPECT_NEAR(r.ate.rot.min, rot_err * 180.0 / M_PI, 1e-6);

  // Noise-free: the transform to 1e-9 and zero error.
  const Synth clean = makeEstimate(gt, s, R, t, 0.0, 99);
  const EvalResult c = evaluate(gt, clean.est, opt);
  EXPECT_NEAR(c.alignment.scale, s, 1e-9);
  EXPECT_LT((c.alignment.R_EtoG - R).norm(), 1e-9);
  EXPECT_LT((c.alignment.p_EinG - t).norm(), 1e-8);
  EXPECT_LT(c.ate.trans.max, 1e-8);
  for (const auto& seg : c.rpe) {
    EXPECT_GT(seg.trans.count, 0u) << seg.length_m;
    EXPECT_LT(seg.trans.max, 1e-8);
  }
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealTrajectory,
                         ::testing::Values("rpg_stereo_desk.tum", "rpg_stereo_monitor.tum",
                                           "dsec_zurich_city_04.tum", "ijrr_poster_6dof.csv"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

TEST(RealTrajectoryRpe, ScaleDriftOnDsecDriveIsTheChordTimesTheDrift) {
  // Without alignment, an estimate that is the truth scaled by (1 + k) about the first pose has
  // RPE translation error k |p_j - p_i| for each ov_eval segment (i, j), and no rotation error.
  if (!test::haveSharedData()) GTEST_SKIP() << "no ../shared/data";
  const auto path = test::sharedData() / "trajectories" / "dsec_zurich_city_04.tum";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " absent";
  const Trajectory gt = io::readTrajectory(path.string());
  const double k = 0.01;
  Trajectory est = gt;
  for (auto& sp : est) sp.T.p = gt.front().T.p + (1.0 + k) * (sp.T.p - gt.front().T.p);
  EvalOptions opt;
  opt.align = AlignMethod::kNone;  // ov_eval's defaults 8..40 m on a ~2 km drive
  const EvalResult r = evaluate(gt, est, opt);
  ASSERT_EQ(r.rpe.size(), 5u);
  for (const auto& seg : r.rpe) {
    EXPECT_GT(seg.trans.count, gt.size() / 2) << seg.length_m;
    for (std::size_t m = 0; m < seg.trans_err_m.size(); ++m) {
      const double chord = (r.gt[seg.end_index[m]].p - r.gt[seg.start_index[m]].p).norm();
      ASSERT_NEAR(seg.trans_err_m[m], k * chord, 1e-9);
    }
    EXPECT_LT(seg.rot.max, 1e-6);
    // The drive is mostly straight at this scale: the median error is close to k L.
    EXPECT_NEAR(seg.trans.median, k * seg.length_m, 0.1 * k * seg.length_m);
  }
}

}  // namespace
}  // namespace esvio::eval
