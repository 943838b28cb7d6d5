#pragma once
// Helpers of the pipeline tests: run a built tool and capture its output, simulate a small
// dataset with the esvio_sim binary (the room of tests/simulation/sim_fixture.h seen by the
// 160 x 120 VECtor rig), and write a minimal hand-made dataset for the bad-input cases.
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "estimator/core/imu.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/trajectory_io.h"
#include "estimator/pipeline/pipeline_config.h"
#include "tests/simulation/sim_fixture.h"

namespace esvio::test::pipeline {

namespace fs = std::filesystem;

struct ToolResult {
  int exit_code = -1;
  std::string out, err;
};

/// The one-line error applyConfigText gives for this YAML (named opts.yaml), "" when it loads.
inline std::string configError(const std::string& yaml) {
  esvio::pipeline::PipelineOptions o;
  esvio::pipeline::RunnerOptions r;
  try {
    esvio::pipeline::applyConfigText(yaml, "opts.yaml", &o, &r);
  } catch (const esvio::io::InputError& e) {
    return e.what();
  }
  return "";
}

inline std::string readAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Runs ESVIO_TOOLS_DIR/<tool> with the arguments; stdout/stderr go to files in `dir`. With
/// timeout_s > 0 the tool is killed after that long (exit code 124), so a test of a former hang
/// fails instead of hanging.
inline ToolResult runTool(const std::string& tool, const std::vector<std::string>& args,
                          const fs::path& dir, int timeout_s = 0) {
  std::string cmd = timeout_s > 0 ? "timeout " + std::to_string(timeout_s) + " " : std::string();
  cmd.append(quote((fs::path(ESVIO_TOOLS_DIR) / tool).string()));
  // append() rather than "literal" + std::string&&: GCC 12 warns falsely (-Wrestrict, PR 105329)
  // on the latter.
  for (const auto& a : args) cmd.append(" ").append(quote(a));
  const fs::path o = dir / (tool + ".stdout"), e = dir / (tool + ".stderr");
  cmd.append(" > ").append(quote(o.string())).append(" 2> ").append(quote(e.string()));
  const int status = std::system(cmd.c_str());
  ToolResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readAll(o);
  r.err = readAll(e);
  return r;
}

inline int countLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

struct SimSpec {
  double duration = 3.0;
  double gt_rate = 30.0;
  double gt_pixel_noise = 1.0;
  double max_render_rate = 400.0;
  double min_render_rate = 100.0;
  uint64_t seed = 1;
  bool no_events = false;  ///< esvio_sim --no-events: IMU, ground truth and gt tracks only
  bool gt_redetect = false;  ///< esvio_sim --gt-redetect: gt track ids come back on revisits
};

/// Simulates the room with the small rig into dir/dataset; returns the dataset path (empty and a
/// gtest failure when esvio_sim fails).
inline fs::path simulateRoom(const fs::path& dir, const SimSpec& spec) {
  const fs::path scene = sim::fixture::writeRoomScene(dir);
  const fs::path calib = dir / "small_rig.yaml";
  io::writeRigCalibration(calib.string(), sim::fixture::smallRig());
  const fs::path out = dir / "dataset";
  std::vector<std::string> args = {
      "--scene", scene.string(), "--rig", calib.string(), "--trajectory", "handheld",
      "--duration", std::to_string(spec.duration), "--noise", "clean", "--seed",
      std::to_string(spec.seed), "--supersampling", "1", "--max-render-rate",
      std::to_string(spec.max_render_rate), "--min-render-rate",
      std::to_string(spec.min_render_rate), "--gt-features", std::to_string(spec.gt_rate),
      "--gt-pixel-noise", std::to_string(spec.gt_pixel_noise), "--quiet", "--out", out.string()};
  if (spec.no_events) args.push_back("--no-events");
  if (spec.gt_redetect) args.push_back("--gt-redetect");
  const ToolResult r = runTool("esvio_sim", args, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return r.exit_code == 0 ? out : fs::path();
}

/// A hand-made dataset: calib.yaml (small rig), imu_seconds of IMU at rest at 200 Hz from
/// t = 10 s, a static ground truth, and gt_features.csv with the given text. No events.
inline fs::path writeMinimalDataset(const fs::path& dir, const std::string& gt_features_csv,
                                    double imu_seconds = 1.0) {
  const fs::path d = dir / "mini";
  fs::create_directories(d);
  io::writeRigCalibration((d / "calib.yaml").string(), sim::fixture::smallRig());
  std::vector<core::ImuSample> imu;
  core::Trajectory gt;
  const int n = static_cast<int>(std::lround(imu_seconds * 200.0));
  for (int k = 0; k <= n; ++k) {
    core::ImuSample s;
    s.t = 10.0 + k * 0.005;
    s.a = core::Vec3(0, 0, 9.81);
    imu.push_back(s);
    gt.push_back({s.t, core::Pose()});
  }
  io::writeImuCsv((d / "imu.csv").string(), imu);
  io::writeTumTrajectory((d / "groundtruth.txt").string(), gt);
  std::ofstream(d / "gt_features.csv") << gt_features_csv;
  return d;
}

}  // namespace esvio::test::pipeline
