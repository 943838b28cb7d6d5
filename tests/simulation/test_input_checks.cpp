// Issue 16, simulator side: inputs that were accepted without a word and gave nonsense.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "estimator/io/input_error.h"
#include "simulator/sim/rig_presets.h"
#include "simulator/sim/trajectory_source.h"
#include "tests/simulation/sim_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
using namespace esvio::sim;
namespace fs = std::filesystem;

namespace {
// A slow hand-held circle (r = 0.5 m at 0.5 rad/s: 0.25 m/s, 0.125 m/s^2) as TUM, positions
// multiplied by `scale` (1 = metres, 1000 = the same motion written in millimetres).
std::string writeCircleTum(const fs::path& dir, const std::string& name, double scale) {
  std::ostringstream s;
  s.precision(12);
  for (int k = 0; k <= 600; ++k) {
    const double t = 0.01 * k, a = 0.5 * t;
    const double qz = std::sin(0.5 * a), qw = std::cos(0.5 * a);
    s << t << " " << scale * 0.5 * std::cos(a) << " " << scale * 0.5 * std::sin(a) << " "
      << scale * 1.4 << " 0 0 " << qz << " " << qw << "\n";
  }
  return esvio::test::writeFile(dir, name, s.str());
}
}  // namespace

TEST(TrajectoryInput, RefusesImplausibleAccelerationsInOneLine) {
  const auto dir = esvio::test::scratchDir();
  core::RigCalibration rig;
  rigPreset("rpg", &rig);
  const MotionRegion region;
  const std::string metres = writeCircleTum(dir, "m.tum", 1.0);
  EXPECT_NO_THROW(makeTrajectory(metres, region, rig, 2.0, 1));
  const std::string mm = writeCircleTum(dir, "mm.tum", 1000.0);
  try {
    makeTrajectory(mm, region, rig, 2.0, 1);
    ADD_FAILURE() << "a trajectory in millimetres was accepted";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_NE(what.find("mm.tum: implies speeds up to 250 m/s"), std::string::npos) << what;
    EXPECT_NE(what.find("physically implausible"), std::string::npos) << what;
  }
}

TEST(EsvioSimTool, ZeroDurationNamesTheFlag) {
  const auto dir = esvio::test::scratchDir();
  const fs::path scene = fixture::writeRoomScene(dir);
  const std::string tool = std::string(ESVIO_TOOLS_DIR) + "/esvio_sim";
  if (!fs::exists(tool)) GTEST_SKIP() << "esvio_sim not built";
  const std::string log = (dir / "log.txt").string();
  const std::string cmd = tool + " --scene " + scene.string() + " --duration 0 --quiet --out " +
                          (dir / "ds").string() + " > " + log + " 2>&1";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("--duration: must be > 0 (got 0)"), std::string::npos) << text;
  EXPECT_EQ(text.find("HandheldOptions"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(dir / "ds"));
}

// The warp's spacings with the linear mode were silently ignored: now a one-line error naming the
// flag, and nothing written.
TEST(EsvioSimTool, WarpSpacingsWithTheLinearModeAreRefused) {
  const auto dir = esvio::test::scratchDir();
  const fs::path scene = fixture::writeRoomScene(dir);
  const std::string tool = std::string(ESVIO_TOOLS_DIR) + "/esvio_sim";
  if (!fs::exists(tool)) GTEST_SKIP() << "esvio_sim not built";
  for (const std::string flag : {"--warp-render-px", "--warp-sample-px"}) {
    SCOPED_TRACE(flag);
    const std::string log = (dir / "log.txt").string();
    const std::string cmd = tool + " --scene " + scene.string() + " --duration 0.05 " + flag +
                            " 4 --quiet --out " + (dir / "ds").string() + " > " + log + " 2>&1";
    EXPECT_NE(std::system(cmd.c_str()), 0);
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("esvio_sim: error: " + flag + ": only with --interpolation warp"),
              std::string::npos)
        << text;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
    EXPECT_FALSE(fs::exists(dir / "ds"));
  }
}
