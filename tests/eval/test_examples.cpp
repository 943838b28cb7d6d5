// The committed example pair (examples/gt.tum, examples/est.tum) is this project's own generator
// output, bit for bit reproducible.
#include <gtest/gtest.h>

#include <filesystem>

#include "estimator/eval/evaluator.h"
#include "estimator/io/trajectory_io.h"
#include "tests/eval/example_trajectories.h"
#include "tests/test_util.h"

namespace esvio::eval {
namespace {

void expectSame(const core::Trajectory& a, const core::Trajectory& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].t, b[i].t) << i;
    ASSERT_EQ(a[i].T.p, b[i].T.p) << i;
    ASSERT_EQ(a[i].T.q.coeffs(), b[i].T.q.coeffs()) << i;
  }
}

TEST(Examples, GeneratorIsDeterministic) {
  const auto a = test::makeExamplePair();
  const auto b = test::makeExamplePair();
  expectSame(a.gt, b.gt);
  expectSame(a.est, b.est);
  EXPECT_EQ(a.gt.size(), 4501u);
  EXPECT_GT(a.est.size(), 2100u);
}

TEST(Examples, CommittedFilesAreTheGeneratorOutput) {
  const auto dir = test::sourceDir() / "examples";
  const auto pair = test::makeExamplePair();
  // Written and read back through the project's TUM writer/reader (exact round trip).
  const auto tmp = test::scratchDir();
  io::writeTumTrajectory((tmp / "gt.tum").string(), pair.gt);
  io::writeTumTrajectory((tmp / "est.tum").string(), pair.est);
  const auto gt = io::readTrajectory((dir / "gt.tum").string());
  const auto est = io::readTrajectory((dir / "est.tum").string());
  expectSame(gt, io::readTrajectory((tmp / "gt.tum").string()));
  expectSame(est, io::readTrajectory((tmp / "est.tum").string()));
}

TEST(Examples, PairHasRealisticDriftAndFullAssociation) {
  const auto pair = test::makeExamplePair();
  const EvalResult r = evaluate(pair.gt, pair.est, EvalOptions{});
  EXPECT_EQ(r.association.size(), pair.est.size());  // 4 ms late, 10 ms max_diff: all match
  EXPECT_GT(r.gt_path_length_m, 80.0);
  // A VIO-like estimate: centimetre-level ATE after se3 alignment, much worse without.
  EXPECT_GT(r.ate.trans.rmse, 0.01);
  EXPECT_LT(r.ate.trans.rmse, 0.5);
  EvalOptions none;
  none.align = AlignMethod::kNone;
  EXPECT_GT(evaluate(pair.gt, pair.est, none).ate.trans.rmse, 1.0);
  // RPE grows with segment length (drift).
  ASSERT_EQ(r.rpe.size(), 5u);  // ~90 m path -> ov_eval's 8..40 m
  EXPECT_LT(r.rpe.front().trans.median, r.rpe.back().trans.median);
}

}  // namespace
}  // namespace esvio::eval
