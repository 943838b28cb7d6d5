// Faulty inputs on hand-made datasets (no simulation): clocks that do not overlap and wrong time
// units are one-line errors before any work; a camera without events, an IMU that stops early or
// has a gap are warnings and counters in --stats, never a crash, a hang or silence.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "estimator/io/dataset.h"
#include "estimator/pipeline/dataset_runner.h"
#include "tests/pipeline/hand_dataset.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace test = esvio::test;
namespace tp = esvio::test::pipeline;
namespace th = esvio::test::hand;
namespace fs = std::filesystem;

namespace {

// A killed run (a former hang) exits 124; a crash gives -1.
constexpr int kTimeout = 60;

// esvio_run on the dataset must fail with exactly one line holding every needle.
void expectOneLineError(const fs::path& dir, const fs::path& ds,
                        const std::vector<std::string>& needles, const char* what,
                        const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"--dataset", ds.string(), "--out", (dir / "t.tum").string(),
                                   "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  fs::remove(dir / "t.tum");
  const tp::ToolResult r = tp::runTool("esvio_run", args, dir, kTimeout);
  EXPECT_EQ(r.exit_code, 1) << what << ": " << r.err;
  EXPECT_EQ(tp::countLines(r.err), 1) << what << ": " << r.err;
  EXPECT_EQ(r.err.rfind("esvio_run: error: ", 0), 0u) << what << ": " << r.err;
  for (const std::string& n : needles)
    EXPECT_NE(r.err.find(n), std::string::npos) << what << ": " << r.err;
  EXPECT_FALSE(fs::exists(dir / "t.tum")) << what;
}

pipeline::InputFaults faultsOf(
    const fs::path& ds, pipeline::FeatureSource features = pipeline::FeatureSource::kEvents) {
  const core::RigCalibration rig = pipeline::readDatasetRig(ds.string());
  pipeline::PipelineOptions opt = pipeline::PipelineOptions::defaultsFor(rig);
  opt.features = features;
  return pipeline::DatasetRunner(ds.string(), rig, opt).inputFaults();
}

}  // namespace

// Events in epoch seconds against an IMU counted from 10 s, imu.csv in nanoseconds (relative
// and epoch), one camera 1e5 s or 1000 s off the other: each ran for hours or gave a wrong
// answer with exit 0; now one line naming the files and their ranges.
TEST(InputFaults, ClocksThatDoNotOverlapAndWrongUnitsAreOneLineErrors) {
  const auto dir = test::scratchDir();
  {
    th::HandSpec s;
    s.events = {th::Span{1.6e9, 1.6e9 + 2}, th::Span{1.6e9, 1.6e9 + 2}};
    const fs::path ds = th::writeHandDataset(dir, s, "epoch_events");
    expectOneLineError(dir, ds,
                       {(ds / "events_left.h5").string() + ": times [1600000000.000, ",
                        "do not overlap imu.csv's [10.000, 12.000] s", "1599999988.",
                        "bring both to seconds of one clock"},
                       "epoch events");
  }
  {
    th::HandSpec s;
    s.imu_time_scale = 1e9;
    s.event_count = {200, 200};
    const fs::path ds = th::writeHandDataset(dir, s, "imu_ns");
    expectOneLineError(dir, ds,
                       {(ds / "imu.csv").string() + ": median sample interval 5e+06 s is "
                                                    "implausible for an IMU"},
                       "imu in ns from 10 s");
    th::HandSpec e = s;
    e.imu = {1.6e9, 1.6e9 + 2};
    e.events = {th::Span{1.6e9, 1.6e9 + 2}, th::Span{1.6e9, 1.6e9 + 2}};
    const fs::path ds_e = th::writeHandDataset(dir, e, "imu_epoch_ns");
    expectOneLineError(dir, ds_e,
                       {(ds_e / "imu.csv").string() + ": time 1.6e+18 s is implausible",
                        "it looks like nanoseconds (divide by 1e9)"},
                       "imu in epoch ns");
  }
  for (const double offset : {1e5, 1000.0}) {
    th::HandSpec s;  // the IMU matches the left camera
    s.event_count = {200, 200};
    s.events[1] = {10.0 + offset, 12.0 + offset};
    const fs::path ds = th::writeHandDataset(dir, s, "offset" + std::to_string(int(offset)));
    expectOneLineError(dir, ds,
                       {(ds / "events_right.h5").string() + ": times [" +
                            std::to_string(10 + static_cast<int>(offset)) + ".0",
                        "do not overlap events_left.h5's [10.0", "(camera clock; "},
                       "camera offset");
  }
}

// A camera file without events (its /ms_to_idx [0]): esvio_run crashed in the reader. Now a
// warning and a counter, and the run goes on with the other camera.
TEST(InputFaults, CameraWithoutEventsIsAWarningNotACrash) {
  const auto dir = test::scratchDir();
  th::HandSpec s;
  s.event_count = {3000, 0};
  const fs::path ds = th::writeHandDataset(dir, s);
  const pipeline::InputFaults f = faultsOf(ds);
  EXPECT_FALSE(f.camera_without_events[0]);
  EXPECT_TRUE(f.camera_without_events[1]);
  ASSERT_EQ(f.warnings.size(), 1u);
  EXPECT_EQ(f.warnings[0], (ds / "events_right.h5").string() +
                               ": no events at all: the right camera is blind for the whole run");

  const tp::ToolResult r =
      tp::runTool("esvio_run",
                  {"--dataset", ds.string(), "--out", (dir / "t.tum").string(), "--quiet", "--init",
                   "groundtruth", "--stats", (dir / "s.json").string()},
                  dir, kTimeout);
  // 3: complete with faults (a blind camera is an input fault, warned and counted).
  ASSERT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err, "esvio_run: warning: " + f.warnings[0] + "\n");
  const nlohmann::json j = nlohmann::json::parse(tp::readAll(dir / "s.json"));
  EXPECT_EQ(j.at("input_faults").at("camera_without_events"), nlohmann::json({false, true}));
  EXPECT_EQ(j.at("events"), nlohmann::json({3000, 0}));

  // Neither camera has events: nothing to track, one line.
  s.event_count = {0, 0};
  const fs::path none = th::writeHandDataset(dir, s, "none");
  expectOneLineError(dir, none, {"no events, and none in events_right.h5 either"}, "no events");

  // One camera with events over half of the other's span only.
  s.event_count = {3000, 3000};
  s.events[1] = {10.0, 11.0};
  const pipeline::InputFaults half = faultsOf(th::writeHandDataset(dir, s, "half"));
  ASSERT_EQ(half.warnings.size(), 1u);
  EXPECT_NE(half.warnings[0].find("the right camera is blind for 1 s of it"), std::string::npos)
      << half.warnings[0];
  EXPECT_NEAR(half.camera_missing_s[1], 1.0, 1e-3);
  EXPECT_EQ(half.camera_missing_s[0], 0.0);
}

// The IMU stops 1 s before the feature tracks end, and has a 0.5 s gap: exit 3 (complete with
// faults), two warning lines and the counters in --stats (and the filter's reset at the gap a third).
TEST(InputFaults, ImuThatStopsEarlyOrHasAGapIsWarnedAndCounted) {
  const auto dir = test::scratchDir();
  std::string frames = "t,id,cam,u,v,u_true,v_true\n";
  for (const char* t : {"10.2", "10.5", "10.9", "11.5", "12"})
    frames += std::string(t) + ",1,0,10,20,10,20\n";
  const fs::path ds = tp::writeMinimalDataset(dir, frames, 1.0);  // IMU over [10, 11] s
  // Cut a gap (10.3, 10.8) out of imu.csv.
  std::vector<core::ImuSample> imu;
  {
    io::ImuCsvReader r((ds / "imu.csv").string());
    for (core::ImuSample m; r.next(&m);)
      if (!(m.t > 10.3 && m.t < 10.8)) imu.push_back(m);
    io::writeImuCsv((ds / "imu.csv").string(), imu);
  }
  const fs::path stats = dir / "s.json";
  const tp::ToolResult r =
      tp::runTool("esvio_run",
                  {"--dataset", ds.string(), "--out", (dir / "t.tum").string(), "--quiet",
                   "--features", "gt", "--init", "groundtruth", "--stats", stats.string()},
                  dir, kTimeout);
  ASSERT_EQ(r.exit_code, 3) << r.err;
  const std::string path = (ds / "imu.csv").string();
  EXPECT_EQ(r.err, "esvio_run: warning: " + path +
                       ": 1 gap(s) longer than 0.05 s (10x the median interval), the longest "
                       "0.5 s after t = 10.300 s: no IMU there\n"
                       "esvio_run: warning: " +
                       path +
                       ": ends 1 s before the feature tracks (last IMU sample at 11.000 s): no "
                       "IMU for the frames after\n"
                       // During the run the filter does not integrate across the gap: it resets
                       // (and, with --init groundtruth, starts again from the ground truth).
                       "esvio_run: warning: the filter reset 1 time(s) (IMU gaps 1, divergences "
                       "0) and initialised again; last: t 10.500000: IMU gap of 0.500 s (bound "
                       "propagator.max_gap 0.100 s)\n");
  EXPECT_EQ(nlohmann::json::parse(tp::readAll(stats)).at("msckf").at("resets").get<int>(), 1);
  const nlohmann::json j = nlohmann::json::parse(tp::readAll(stats)).at("input_faults");
  EXPECT_EQ(j.at("imu_gaps").get<int>(), 1);
  EXPECT_NEAR(j.at("imu_gap_max_s").get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(j.at("imu_missing_end_s").get<double>(), 1.0, 1e-9);
  EXPECT_EQ(j.at("imu_missing_start_s").get<double>(), 0.0);
  EXPECT_EQ(j.at("warnings").size(), 2u);
  EXPECT_EQ(j.at("imu_samples").get<std::size_t>(), imu.size());
  EXPECT_EQ(imu.size(), 102u);
}
