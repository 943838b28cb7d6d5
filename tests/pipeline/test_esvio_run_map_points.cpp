// esvio_run with the voxel map (--map-points on) end to end on a small simulated room: the map
// points are registered and used, the Table III timing rows and the map-point counters are
// reported, the trajectory stays as accurate as without them, and the three ablation switches
// reject bad values with one line.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "estimator/eval/evaluator.h"
#include "estimator/io/trajectory_io.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace test = esvio::test;
namespace tp = esvio::test::pipeline;
namespace fs = std::filesystem;

namespace {
// esvio_run on gt features from a ground-truth start with `extra` flags; its --stats JSON into
// *stats, its stdout into *out (optional); returns the ATE (se3, translation RMSE) against gt.
double runOnGtFeatures(const fs::path& dir, const fs::path& ds, const core::Trajectory& gt,
                       const std::vector<std::string>& extra, const std::string& name,
                       nlohmann::json* stats, std::string* out = nullptr) {
  const fs::path traj = dir / (name + ".tum"), js = dir / (name + ".json");
  std::vector<std::string> args = {"--dataset",  ds.string(), "--out",  traj.string(),
                                   "--features", "gt",        "--init", "groundtruth",
                                   "--stats",    js.string(), "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  const tp::ToolResult r = tp::runTool("esvio_run", args, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (out) *out = r.out;
  std::ifstream(js) >> *stats;
  return eval::evaluate(gt, io::readTrajectory(traj.string())).ate.trans.rmse;
}
}  // namespace

TEST(EsvioRunMapPoints, GtFeaturesWithMapPointsOnAndTheAblationSwitches) {
  const auto dir = test::scratchDir();
  tp::SimSpec spec;
  spec.duration = 12.0;
  spec.no_events = true;
  const fs::path ds = tp::simulateRoom(dir, spec);
  ASSERT_FALSE(ds.empty());
  const core::Trajectory gt = io::readTrajectory((ds / "groundtruth.txt").string());
  auto run = [&](const std::vector<std::string>& extra, const std::string& name,
                 nlohmann::json* stats, std::string* out) {
    return runOnGtFeatures(dir, ds, gt, extra, name, stats, out);
  };

  nlohmann::json off_js, on_js, seq_js;
  std::string off_out, on_out, seq_out;
  const double ate_off = run({}, "off", &off_js, &off_out);
  // keep_history is one of the options that had no key before issue 17 (it only keeps the
  // retired points for output): set here through esvio_run --set.
  const double ate_on = run({"--map-points", "on", "--set", "msckf.map_points.keep_history=true"},
                            "on", &on_js, &on_out);
  const double ate_seq = run({"--map-points", "on", "--selection", "sequential", "--management",
                              "none"},
                             "seq", &seq_js, &seq_out);
  std::printf("room 12 s: ATE off %.4f m, map points %.4f m, sequential + no management %.4f m\n",
              ate_off, ate_on, ate_seq);
  EXPECT_FALSE(off_js.contains("map_points"));
  ASSERT_TRUE(on_js.contains("map_points")) << on_js.dump();
  const nlohmann::json& mp = on_js["map_points"];
  EXPECT_GT(mp["registered"].get<int>(), 10);
  EXPECT_GT(mp["points_used"].get<int>(), 100);
  EXPECT_EQ(mp["management"]["accepted"].get<int>(), mp["registered"].get<int>());
  EXPECT_EQ(on_js["options"]["msckf.map_points.enabled"], "true");
  EXPECT_EQ(on_js["options"]["msckf.map_points.keep_history"], "true");
  EXPECT_EQ(off_js["options"]["msckf.map_points.keep_history"], "false");
  EXPECT_EQ(seq_js["options"]["msckf.map_points.selection.mode"], "sequential");
  EXPECT_EQ(seq_js["options"]["msckf.map_points.management.enabled"], "false");
  EXPECT_EQ(seq_js["map_points"]["management"]["rejected_proximity"].get<int>(), 0);
  // Table III rows; the voxel time is measured with map points on and zero without.
  EXPECT_NE(on_out.find("(d) voxel map"), std::string::npos) << on_out;
  EXPECT_NE(on_out.find("map points:"), std::string::npos) << on_out;
  EXPECT_GT(on_js["timing"]["voxel_map"]["total_s"].get<double>(), 0.0);
  EXPECT_EQ(off_js["timing"]["voxel_map"]["total_s"].get<double>(), 0.0);
  // Same bound as the run without map points (test_esvio_run.cpp (a)): a wrong map-point update
  // (sign, frame, double use of a measurement) costs more than that.
  EXPECT_LT(ate_on, 0.02);
  EXPECT_LT(ate_seq, 0.02);

  for (const auto& [flag, bad, needle] :
       std::vector<std::array<std::string, 3>>{{"--map-points", "maybe", "expected on or off"},
                                               {"--selection", "random", "expected voxel or sequential"},
                                               {"--management", "some", "expected voxel_aware or none"}}) {
    const tp::ToolResult r =
        tp::runTool("esvio_run",
                    {"--dataset", ds.string(), "--out", (dir / "bad.tum").string(), "--features",
                     "gt", "--quiet", flag, bad},
                    dir);
    EXPECT_NE(r.exit_code, 0) << flag;
    EXPECT_EQ(tp::countLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(flag + ": " + needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "bad.tum"));
  }
}

// Dormant map points (msckf.map_points.max_dormant): on ground-truth tracks whose ids come back
// when the camera returns (esvio_sim --gt-redetect), points that left the view stay in the state
// and are updated again when their track comes back.
TEST(EsvioRunMapPoints, DormantPointsAreUpdatedAgainWhenTheirTracksComeBack) {
  const auto dir = test::scratchDir();
  tp::SimSpec spec;
  spec.duration = 20.0;
  spec.no_events = true;
  spec.gt_redetect = true;
  const fs::path ds = tp::simulateRoom(dir, spec);
  ASSERT_FALSE(ds.empty());
  const core::Trajectory gt = io::readTrajectory((ds / "groundtruth.txt").string());
  auto run = [&](const std::vector<std::string>& extra, const std::string& name,
                 nlohmann::json* stats) {
    return runOnGtFeatures(dir, ds, gt, extra, name, stats);
  };

  nlohmann::json off_js, on_js, dormant_js;
  const double ate_off = run({}, "off", &off_js);
  const double ate_on = run({"--map-points", "on"}, "on", &on_js);
  const double ate_dormant = run({"--map-points", "on", "--set", "msckf.map_points.max_dormant=50"},
                                 "dormant", &dormant_js);
  const nlohmann::json& on = on_js["map_points"];
  const nlohmann::json& d = dormant_js["map_points"];
  std::printf(
      "room 20 s, ids come back: ATE off %.4f m, map points %.4f m, with 50 dormant "
      "%.4f m; reobserved %d, evicted dormant %d, dormant at the end %d\n",
      ate_off, ate_on, ate_dormant, d["reobserved"].get<int>(), d["evicted_dormant"].get<int>(),
      d["dormant"].get<int>());
  // Without the option nothing is dormant; with it points come back and the budget holds.
  EXPECT_EQ(on["reobserved"].get<int>(), 0);
  EXPECT_EQ(on["dormant"].get<int>(), 0);
  EXPECT_EQ(on["evicted_dormant"].get<int>(), 0);
  EXPECT_GT(d["reobserved"].get<int>(), 10);  // measured 25 (the office over 60 s: 500-600)
  EXPECT_LE(d["dormant"].get<int>(), 50);
  EXPECT_EQ(dormant_js["options"]["msckf.map_points.max_dormant"], "50");
  EXPECT_LT(ate_dormant, 0.02);

  // With an output folder, summary.json judges the map against the dataset's true points.
  const fs::path out = dir / "dormant_out";
  const tp::ToolResult r = tp::runTool(
      "esvio_run",
      {"--dataset", ds.string(), "--out", out.string(), "--features", "gt", "--init", "groundtruth",
       "--quiet", "--map-points", "on", "--set", "msckf.map_points.max_dormant=50"},
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json summary;
  std::ifstream(out / "summary.json") >> summary;
  ASSERT_TRUE(summary.contains("map_purity_gt_points")) << summary.dump();
  const nlohmann::json& pur = summary["map_purity_gt_points"];
  std::printf("map purity %.3f of %d points, error median %.4f m\n", pur["purity"].get<double>(),
              pur["evaluated"].get<int>(), pur["error_median_m"].get<double>());
  EXPECT_EQ(pur["evaluated"].get<int>(), pur["points"].get<int>());
  EXPECT_EQ(pur["points"].get<int>(), d["registered"].get<int>());
  EXPECT_GT(pur["purity"].get<double>(), 0.8);
  EXPECT_LT(pur["error_median_m"].get<double>(), 0.02);
  EXPECT_NE(r.out.find("map purity"), std::string::npos) << r.out;
}
