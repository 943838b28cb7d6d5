// End-to-end: esvio_sim writes a small dataset, esvio_run estimates the trajectory, estimator/eval
// scores it; and every kind of bad input makes esvio_run fail cleanly.
#include <gtest/gtest.h>

#include <array>

#include "estimator/eval/evaluator.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/trajectory_io.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace test = esvio::test;
namespace tp = esvio::test::pipeline;
namespace fs = std::filesystem;

namespace {

struct Score {
  size_t poses = 0;
  double ate = 0.0;   ///< m, RMSE after SE(3) alignment (evo_ape -a)
  double path = 0.0;  ///< m, matched ground-truth path length
};

Score score(const fs::path& dataset, const fs::path& est_path) {
  const core::Trajectory gt = io::readTrajectory((dataset / "groundtruth.txt").string());
  const core::Trajectory est = io::readTrajectory(est_path.string());
  const eval::EvalResult r = eval::evaluate(gt, est);
  EXPECT_EQ(r.association.size(), est.size());  // every pose has ground truth within 10 ms
  return {est.size(), r.ate.trans.rmse, r.gt_path_length_m};
}

}  // namespace

// (a) The filter on the simulator's ground-truth feature tracks (1 px noise), started at the
// ground truth: one pose per gt frame, and a small ATE.
TEST(EsvioRun, GtFeaturesWithGroundTruthInitTrackTheRoomTrajectory) {
  const auto dir = test::scratchDir();
  tp::SimSpec spec;
  spec.duration = 3.0;
  // The events are not used here: render as little as the simulator allows (the gt features
  // render their own depth at 30 Hz, independent of this rate).
  spec.max_render_rate = spec.min_render_rate = 50.0;
  const fs::path ds = tp::simulateRoom(dir, spec);
  ASSERT_FALSE(ds.empty());
  const fs::path out = dir / "traj.tum", stats = dir / "stats.json";
  const tp::ToolResult r =
      tp::runTool("esvio_run",
                  {"--dataset", ds.string(), "--out", out.string(), "--features", "gt", "--init",
                   "groundtruth", "--stats", stats.string(), "--quiet"},
                  dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("features used"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(stats));
  // gt frames at 30 Hz over [t0, t0 + 3] s, both ends: 91; each one is a pose.
  const Score s = score(ds, out);
  EXPECT_EQ(s.poses, 91u);
  std::printf("[gt features] poses %zu path %.2f m ATE %.4f m (%.2f %%)\n", s.poses, s.path, s.ate,
              100.0 * s.ate / s.path);
  EXPECT_GT(s.path, 0.5);
  // Measured 0.0060 m RMSE over a 3.67 m path (0.16 %). 1 px noise at f = 82 px on walls ~2 m
  // away is ~2.5 cm per observation; ~100 features per frame bring the filter to mm level.
  // 0.02 m leaves 3x margin for platform-dependent rounding in the rendering; an initialisation
  // or clock mistake (a frame a period off, a wrong velocity) costs > 5 cm.
  EXPECT_LT(s.ate, 0.02);
}

// (b) The full system: events -> time surfaces -> KLT -> MSCKF on a tiny dataset.
TEST(EsvioRun, EventsWithGroundTruthInitStayNearTheTrajectory) {
  const auto dir = test::scratchDir();
  tp::SimSpec spec;
  spec.duration = 2.0;
  spec.gt_rate = 0.0;
  const fs::path ds = tp::simulateRoom(dir, spec);
  ASSERT_FALSE(ds.empty());
  const fs::path out = dir / "traj.tum", stats = dir / "stats.json";
  const tp::ToolResult r =
      tp::runTool("esvio_run",
                  {"--dataset", ds.string(), "--out", out.string(), "--features", "events",
                   "--init", "groundtruth", "--stats", stats.string(), "--quiet"},
                  dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(a) event processing"), std::string::npos) << r.out;
  const Score s = score(ds, out);
  std::printf("[events] poses %zu path %.2f m ATE %.4f m (%.2f %%)\n", s.poses, s.path, s.ate,
              100.0 * s.ate / s.path);
  // 30 Hz frames from one period after the first event t0 (within the first ms) up to the end
  // of the 2 s of events: t0 + k / 30 for k = 1..59.
  EXPECT_EQ(s.poses, 59u);
  // Measured 0.0073 m over 2.49 m (0.29 %). The bound is loose on purpose (7x): the front-end's
  // KLT on 160 x 120 time surfaces is sensitive to floating-point detail (OpenCV SIMD paths,
  // sanitizer builds), so the exact tracks and hence the error vary by platform; divergence or a
  // broken clock / id mapping costs > 0.3 m in 2 s, which this still catches.
  EXPECT_LT(s.ate, 0.05);
  const std::string js = tp::readAll(stats);
  EXPECT_NE(js.find("\"tracking\""), std::string::npos);

  // Bit-identical output whatever the read window: the front-end cuts frames by time, not by
  // batch, and the filter only ever sees IMU up to each frame.
  const std::string cfg = test::writeFile(dir, "window.yaml", "runner: {event_window: 0.0037}\n");
  const fs::path out_w = dir / "window.tum";
  const tp::ToolResult rw =
      tp::runTool("esvio_run",
                  {"--dataset", ds.string(), "--out", out_w.string(), "--features", "events",
                   "--init", "groundtruth", "--config", cfg, "--quiet"},
                  dir);
  ASSERT_EQ(rw.exit_code, 0) << rw.err;
  EXPECT_EQ(tp::readAll(out_w), tp::readAll(out));

  // The same with --init auto: the Msckf's own initialisation (a handheld start is moving, so
  // its dynamic initialiser) takes over after a few frames; the poses before it are missing.
  // The default dynamic window (2 s) is the whole dataset: a 1 s window, set through the config.
  const std::string cfg_init = test::writeFile(
      dir, "init.yaml", "msckf: {initializer: {dynamic: {window: 1.0, min_span: 0.8}}}\n");
  const fs::path out_auto = dir / "auto.tum";
  const tp::ToolResult ra =
      tp::runTool("esvio_run",
                  {"--dataset", ds.string(), "--out", out_auto.string(), "--features", "events",
                   "--init", "auto", "--config", cfg_init, "--quiet"},
                  dir);
  ASSERT_EQ(ra.exit_code, 0) << ra.err;
  const Score sa = score(ds, out_auto);
  std::printf("[events, auto init] poses %zu path %.2f m ATE %.4f m\n", sa.poses, sa.path, sa.ate);
  // Measured: 35 poses (dynamic init at 0.83 s), 0.013 m; an earlier Msckf revision gave 47
  // poses from 0.43 s. Loose: the initialiser is another module's and still changing; this
  // checks the pass-through, not its accuracy.
  EXPECT_GE(sa.poses, 30u);
  EXPECT_LT(sa.ate, 0.1);
}

// (d) esvio_sim --no-events, for runs on the ground-truth tracks only: nothing is rendered, the
// event and label files are valid and empty, and the IMU, ground truth and tracks are those of
// the full simulation bit for bit, so esvio_run --features gt gives the very same trajectory.
TEST(EsvioRun, NoEventsDatasetRunsOnGtFeaturesExactlyAsTheFullOne) {
  const auto dir = test::scratchDir();
  tp::SimSpec spec;
  spec.duration = 1.0;
  spec.max_render_rate = spec.min_render_rate = 50.0;
  const fs::path full_dir = dir / "full", gt_dir = dir / "no_events";
  fs::create_directories(full_dir);
  fs::create_directories(gt_dir);
  const fs::path full = tp::simulateRoom(full_dir, spec);
  spec.no_events = true;
  const fs::path gt_only = tp::simulateRoom(gt_dir, spec);
  ASSERT_FALSE(full.empty());
  ASSERT_FALSE(gt_only.empty());

  io::DatasetPaths::fromDirectory(gt_only.string()).checkComplete(true);
  for (const char* f : {"calib.yaml", "imu.csv", "imu_bias.csv", "groundtruth.txt",
                        "gt_features.csv", "gt_points.csv"})
    EXPECT_EQ(tp::readAll(gt_only / f), tp::readAll(full / f)) << f;
  const core::RigCalibration rig = io::readRigCalibration((gt_only / "calib.yaml").string());
  for (int i = 0; i < 2; ++i) {
    const std::string cam = i == 0 ? "left" : "right";
    const int w = rig.cam[i].model.width(), h = rig.cam[i].model.height();
    EXPECT_GT(io::DsecEventReader((full / ("events_" + cam + ".h5")).string(), w, h).size(), 1000u);
    EXPECT_EQ(io::DsecEventReader((gt_only / ("events_" + cam + ".h5")).string(), w, h).size(), 0u);
    EXPECT_EQ(io::DsecLabelReader((gt_only / ("labels_" + cam + ".h5")).string()).size(), 0u);
  }
  const auto meta = io::readMetaYaml((gt_only / "meta.yaml").string());
  EXPECT_EQ(meta.at("no_events"), "true");
  EXPECT_EQ(meta.at("stats.renders"), "0");
  EXPECT_EQ(io::readMetaYaml((full / "meta.yaml").string()).count("no_events"), 0u);

  std::array<std::string, 2> traj;
  for (int k = 0; k < 2; ++k) {
    const fs::path ds = k == 0 ? full : gt_only, out = dir / (k == 0 ? "full.tum" : "gt.tum");
    const tp::ToolResult r = tp::runTool("esvio_run",
                                         {"--dataset", ds.string(), "--out", out.string(),
                                          "--features", "gt", "--init", "groundtruth", "--quiet"},
                                         dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    traj[k] = tp::readAll(out);
  }
  EXPECT_EQ(traj[1], traj[0]);
  const Score s = score(gt_only, dir / "gt.tum");
  std::printf("[no events, gt features] poses %zu path %.2f m ATE %.4f m\n", s.poses, s.path,
              s.ate);
  // gt frames at 30 Hz over [t0, t0 + 1] s, both ends; the bound as in (a).
  EXPECT_EQ(s.poses, 31u);
  EXPECT_LT(s.ate, 0.02);
}

// (c) Bad inputs: one line on stderr naming the file, a non-zero exit, and the output untouched.
TEST(EsvioRun, BadInputsFailWithOneLineAndWriteNothing) {
  const auto dir = test::scratchDir();
  const std::string head = "t,id,cam,u,v,u_true,v_true\n";
  const fs::path out = dir / "traj.tum";
  const std::string old = "# an older result that must survive\n";
  auto expectFailure = [&](const std::vector<std::string>& extra, const std::string& needle,
                           const char* what) {
    std::ofstream(out) << old;
    std::vector<std::string> args = {"--out", out.string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const tp::ToolResult r = tp::runTool("esvio_run", args, dir);
    EXPECT_NE(r.exit_code, 0) << what;
    EXPECT_EQ(tp::countLines(r.err), 1) << what << ": " << r.err;
    EXPECT_EQ(r.err.rfind("esvio_run: error: ", 0), 0u) << what << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << what << ": " << r.err;
    EXPECT_EQ(tp::readAll(out), old) << what;
    EXPECT_EQ(r.out, "") << what;
  };
  const fs::path good = tp::writeMinimalDataset(dir, head + "10.1,1,0,10,20,10,20\n");
  expectFailure({"--dataset", (dir / "nope").string()},
                (dir / "nope").string() + ": no such dataset", "missing dir");
  {
    const fs::path d = dir / "no_imu";
    fs::create_directories(d);
    fs::copy_file(good / "calib.yaml", d / "calib.yaml");
    fs::copy_file(good / "gt_features.csv", d / "gt_features.csv");
    expectFailure({"--dataset", d.string(), "--features", "gt"}, "imu.csv: missing file",
                  "missing imu");
  }
  {
    const fs::path d = dir / "no_calib";
    fs::create_directories(d);
    expectFailure({"--dataset", d.string()}, "calib.yaml: missing file", "missing calib");
  }
  expectFailure({"--dataset", good.string(), "--features", "events"},
                "events_left.h5: missing file", "missing events");
  {
    const fs::path d = dir / "no_gt";
    fs::create_directories(d);
    for (const char* f : {"calib.yaml", "imu.csv", "gt_features.csv"})
      fs::copy_file(good / f, d / f);
    expectFailure({"--dataset", d.string(), "--features", "gt", "--init", "groundtruth"},
                  "groundtruth.txt: missing file", "missing groundtruth");
  }
  {
    const fs::path d = tp::writeMinimalDataset(
        dir / "bad_line", head + "10.1,1,0,10,20,10,20\n10.1,2,0,1x,20,10,20\n");
    expectFailure({"--dataset", d.string(), "--features", "gt", "--init", "groundtruth"},
                  "gt_features.csv:3: column 4 (u) is not a number", "malformed line");
  }
  {
    const fs::path d = tp::writeMinimalDataset(
        dir / "order", head + "10.2,1,0,10,20,10,20\n10.1,1,0,10,20,10,20\n");
    expectFailure({"--dataset", d.string(), "--features", "gt", "--init", "groundtruth"},
                  "gt_features.csv:3: t 10.1 is before", "out of order");
  }
  {
    const std::string cfg =
        test::writeFile(dir, "opts.yaml", "msckf:\n  updatr: {pixel_sigma: 1}\n");
    expectFailure({"--dataset", good.string(), "--features", "gt", "--config", cfg},
                  cfg + ":msckf.updatr: unknown key (line 2)", "unknown config key");
  }
  {
    const std::string cfg = test::writeFile(dir, "neg.yaml", "msckf: {max_clones: 1}\n");
    expectFailure({"--dataset", good.string(), "--features", "gt", "--config", cfg},
                  cfg + ": msckf.max_clones: must be >= 2", "invalid config value");
  }
  // --set: the options table's keys and types, checked before any file is read, then validate().
  expectFailure(
      {"--dataset", good.string(), "--features", "gt", "--set", "msckf.updater.threads=two"},
      "--set msckf.updater.threads: expected an integer, got 'two'", "--set bad type");
  expectFailure({"--dataset", good.string(), "--features", "gt", "--set", "msckf.updater.thread=2"},
                "--set msckf.updater.thread: unknown key", "--set unknown key");
  expectFailure({"--dataset", good.string(), "--features", "gt", "--set", "msckf.max_clones=1"},
                "--set: msckf.max_clones: must be >= 2", "--set invalid value");
  expectFailure({"--dataset", good.string(), "--features", "lines"},
                "--features: expected events or gt", "bad --features");
  // A fresh output path is not created either.
  const fs::path fresh = dir / "fresh.tum";
  const tp::ToolResult r = tp::runTool(
      "esvio_run", {"--dataset", (dir / "nope").string(), "--out", fresh.string(), "--quiet"}, dir);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(fresh));
  // No temporary left behind by any of the runs.
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// Auto init is passed through to the Msckf: on a start at rest its static initialiser takes
// over once it has a full window (1 s) of IMU before a frame; before that no pose is output, and a
// run that never initialises fails with a hint instead of writing an empty trajectory.
TEST(EsvioRun, AutoInitIsTheFiltersOwnInitialisation) {
  const auto dir = test::scratchDir();
  const std::string head = "t,id,cam,u,v,u_true,v_true\n";
  const std::string early = head + "10.5,1,0,10,20,10,20\n10.9,1,0,10,20,10,20\n";
  const std::string frames = early + "11.2,1,0,10,20,10,20\n11.5,1,0,10,20,10,20\n";
  {
    // IMU over [10, 11] s only: no frame has 1 s of IMU before it.
    const fs::path d = tp::writeMinimalDataset(dir / "short", early, 1.0);
    const fs::path out = dir / "short.tum";
    const tp::ToolResult r = tp::runTool(
        "esvio_run",
        {"--dataset", d.string(), "--out", out.string(), "--features", "gt", "--quiet"}, dir);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(tp::countLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("never initialised"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  {
    // IMU over [10, 12] s: the frames at 11.2 and 11.5 s have their window; the first of them
    // initialises, both give a pose, at the frames' IMU times.
    const fs::path d = tp::writeMinimalDataset(dir / "long", frames, 2.0);
    const fs::path out = dir / "long.tum";
    const tp::ToolResult r = tp::runTool(
        "esvio_run",
        {"--dataset", d.string(), "--out", out.string(), "--features", "gt", "--quiet"}, dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const core::Trajectory est = io::readTrajectory(out.string());
    ASSERT_EQ(est.size(), 2u);
    EXPECT_EQ(est[0].t, 11.2);
    EXPECT_EQ(est[1].t, 11.5);
    // At rest: gravity along the IMU z, so the estimate stays level and still.
    EXPECT_LT(est[1].T.p.norm(), 1e-3);
    EXPECT_NE(r.out.find("initialised at t 11.200"), std::string::npos) << r.out;
  }
}
