// The MSCKF on a bundled scene's driving trajectory (issue #6, "Done when"): scenes/street.yaml
// seen by the DSEC-like rig (640x480) on the `driving` trajectory, ground-truth feature tracks
// at 30 Hz with 1 px noise and the default IMU noise, 20 s (~200 m). The filter starts twice:
// from the ground truth (explicit, --init groundtruth: the estimate is in the ground-truth frame,
// so the unaligned ATE is the number) and by itself (--init auto: the dynamic initialiser, yaw
// and origin free, so position + yaw alignment). Bound: ATE <= 0.05 % of the distance.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "estimator/eval/evaluator.h"
#include "estimator/io/trajectory_io.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace fs = std::filesystem;
namespace tp = esvio::test::pipeline;

namespace {

struct Score {
  size_t poses = 0;
  double ate = 0.0;   ///< m, translation RMSE after the alignment
  double path = 0.0;  ///< m, ground-truth path length over the matched poses
};

Score score(const fs::path& dataset, const fs::path& est_path, eval::AlignMethod align) {
  const core::Trajectory gt = io::readTrajectory((dataset / "groundtruth.txt").string());
  const core::Trajectory est = io::readTrajectory(est_path.string());
  eval::EvalOptions o;
  o.align = align;
  const eval::EvalResult r = eval::evaluate(gt, est, o);
  EXPECT_EQ(r.association.size(), est.size());
  return {est.size(), r.ate.trans.rmse, r.gt_path_length_m};
}

}  // namespace

TEST(BundledScene, StreetDrivingOnGroundTruthTracksWithin005Percent) {
  const fs::path dir = test::scratchDir();
  const fs::path ds = dir / "street";
  // Events are not needed (--no-events: nothing rendered for them; the gt tracks render their
  // own depth at 30 Hz).
  const tp::ToolResult sim = tp::runTool(
      "esvio_sim",
      {"--scene", (fs::path(ESVIO_SOURCE_DIR) / "scenes" / "street.yaml").string(), "--rig",
       "dsec", "--trajectory", "driving", "--duration", "20", "--noise", "clean", "--seed", "1",
       "--compression", "none", "--gt-features", "30", "--gt-pixel-noise", "1", "--no-events",
       "--quiet", "--out", ds.string()},
      dir);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;

  const fs::path out_gt = dir / "gt_init.tum";
  tp::ToolResult r = tp::runTool("esvio_run", {"--dataset", ds.string(), "--out", out_gt.string(),
                                               "--features", "gt", "--init", "groundtruth",
                                               "--quiet"},
                                 dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Score sg = score(ds, out_gt, eval::AlignMethod::kNone);
  std::printf("[street, groundtruth init] poses %zu path %.1f m ATE (unaligned) %.4f m (%.4f %%)\n",
              sg.poses, sg.path, sg.ate, 100.0 * sg.ate / sg.path);
  EXPECT_EQ(sg.poses, 601u);  // 30 Hz over [0, 20] s
  EXPECT_GT(sg.path, 150.0);
  // Measured 52.9 mm over 204.4 m (0.026 %).
  EXPECT_LE(sg.ate, 0.0005 * sg.path);

  const fs::path out_auto = dir / "auto_init.tum";
  r = tp::runTool("esvio_run", {"--dataset", ds.string(), "--out", out_auto.string(),
                                "--features", "gt", "--init", "auto", "--quiet"},
                  dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("dynamic"), std::string::npos) << r.out;
  const Score sa = score(ds, out_auto, eval::AlignMethod::kPosYaw);
  std::printf("[street, auto init] poses %zu path %.1f m ATE (posyaw) %.4f m (%.4f %%)\n",
              sa.poses, sa.path, sa.ate, 100.0 * sa.ate / sa.path);
  // The dynamic initialiser takes the first 2 s window: 601 - 57 poses.
  EXPECT_GE(sa.poses, 530u);
  // Measured 45.5 mm over 185.4 m (0.025 %); the first initialiser version gave 849 mm (0.42 %).
  EXPECT_LE(sa.ate, 0.0005 * sa.path);
}
