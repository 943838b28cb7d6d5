// esvio_noise_report end to end. (1) A static camera in front of the desk scene: no
// signal, so every event is noise and the simulator's labels say exactly how much of each
// source there is; the report's background rate and hot pixels must agree with them, for the
// preset fitted to the DVXplorer and for the noisy one (1 s). (2) The three real recordings of
// ../shared/data/events: the event count, span and polarity split the report prints are the
// README's (an independent decoder's). (3) The presets fitted to two of them (prophesee_gen3,
// dvxplorer), simulated on the still scene, give the recordings' background rate, its ON share,
// hot-pixel fraction and hot-pixel rate within a factor of 1.5 (issue 15's bound).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
namespace tp = esvio::test::pipeline;

namespace {

bool haveTools() {
  return fs::exists(fs::path(ESVIO_TOOLS_DIR) / "esvio_sim") &&
         fs::exists(fs::path(ESVIO_TOOLS_DIR) / "esvio_noise_report");
}

nlohmann::json report(const std::vector<std::string>& args, const fs::path& dir) {
  const std::string json = (dir / "report.json").string();
  std::vector<std::string> a = args;
  a.push_back("--json");
  a.push_back(json);
  const tp::ToolResult r = tp::runTool("esvio_noise_report", a, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(json);
  return nlohmann::json::parse(in);
}

// A TUM trajectory that does not move (the desk seen from its first hand-held pose), 0..3 s.
std::string staticTrajectory(const fs::path& dir) {
  std::string text;
  for (int k = 0; k <= 30; ++k)
    text += std::to_string(0.1 * k) +
            " 0.18146599 -0.02977555 1.41165200 -0.70334011 0.02624594 -0.02568419 0.70990433\n";
  return esvio::test::writeFile(dir, "static.tum", text);
}

}  // namespace

TEST(NoiseReport, BackgroundAndHotPixelsOfAStaticSceneMatchTheLabels) {
  if (!haveTools()) GTEST_SKIP() << "tools not built";
  const fs::path dir = esvio::test::scratchDir();
  const std::string traj = staticTrajectory(dir);
  for (const std::string preset : {"dvxplorer", "noisy"}) {
    const fs::path ds = dir / preset;
    const tp::ToolResult sim =
        tp::runTool("esvio_sim",
                    {"--scene", (esvio::test::sourceDir() / "scenes/desk.yaml").string(), "--rig",
                     "rpg", "--trajectory", traj, "--duration", "1", "--noise", preset, "--seed",
                     "3", "--quiet", "--supersampling", "1", "--out", ds.string()},
                    dir);
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const nlohmann::json j = report({"--events", ds.string()}, dir);
    ASSERT_EQ(j["cameras"].size(), 2u);
    for (const nlohmann::json& c : j["cameras"]) {
      const double px = c["width"].get<double>() * c["height"].get<double>();
      const double span = c["span_s"].get<double>();
      const auto& l = c["labels"];
      EXPECT_EQ(l["signal"].get<std::size_t>(), 0u) << preset;  // nothing moves
      const double truth = (l["shot"].get<double>() + l["leak"].get<double>()) / (px * span);
      EXPECT_NEAR(c["background_rate_hz"].get<double>(), truth, 0.05 * truth) << preset;
      // Every simulated hot pixel is found; at most a few pixels of a fast background as well.
      const std::size_t hot_true = l["hot_pixels"].get<std::size_t>();
      const std::size_t hot = c["hot_pixels"]["count"].get<std::size_t>();
      EXPECT_GE(hot, hot_true) << preset;
      EXPECT_LE(hot, hot_true + hot_true / 10 + 1) << preset;
    }
  }
}

TEST(NoiseReport, RealRecordingsCountsSpansAndPolarityAreTheReadmeFigures) {
  if (!haveTools()) GTEST_SKIP() << "tools not built";
  if (!esvio::test::haveSharedData()) GTEST_SKIP() << "../shared/data absent";
  const fs::path dir = esvio::test::scratchDir();
  struct Sample {
    const char* file;
    std::size_t events, on;
    double first_us, last_us;
  };
  // ../shared/data/README.md and tests/io/reference_decode.py (an independent decoder).
  const Sample samples[] = {
      {"prophesee_gen3_evt2_sample.raw", 539481, 367855, 1317888, 1367888},
      {"prophesee_gen41_evt3_sample.raw", 219596, 115532, 11718656, 11727457},
      {"dvxplorer_sample.aedat4", 111954, 55023, 1605537493718345, 1605537494308262},
  };
  for (const Sample& s : samples) {
    const nlohmann::json j =
        report({"--events", (esvio::test::sharedData() / "events" / s.file).string()}, dir);
    const nlohmann::json& c = j["cameras"][0];
    EXPECT_EQ(c["events"].get<std::size_t>(), s.events) << s.file;
    EXPECT_DOUBLE_EQ(c["on_fraction"].get<double>(), static_cast<double>(s.on) / s.events)
        << s.file;
    EXPECT_NEAR(c["span_s"].get<double>(), (s.last_us - s.first_us) / 1e6, 1e-6) << s.file;
  }
}

// A bag topic (tests/io/write_test_bag.py: DVS event k is ON when k % 3 == 0, 10 us apart).
TEST(NoiseReport, ReadsABagTopic) {
  if (!haveTools()) GTEST_SKIP() << "tools not built";
  if (std::system("/usr/bin/python3 -c 'import rosbag, genpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "python3-rosbag not installed (tools/install_deps.sh)";
  const fs::path dir = esvio::test::scratchDir();
  const std::string bag = (dir / "rec.bag").string();
  ASSERT_EQ(
      std::system(("/usr/bin/python3 " +
                   tp::quote((esvio::test::sourceDir() / "tests/io/write_test_bag.py").string()) +
                   " " + tp::quote(bag))
                      .c_str()),
      0);
  const tp::ToolResult r = tp::runTool("esvio_noise_report", {"--events", bag}, dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("name its event topic with --topic"), std::string::npos) << r.err;
  const nlohmann::json j = report({"--events", bag, "--topic", "/davis/right/events"}, dir);
  const nlohmann::json& c = j["cameras"][0];
  EXPECT_EQ(c["events"].get<std::size_t>(), 10000u);
  EXPECT_EQ(c["width"].get<int>(), 346);
  EXPECT_DOUBLE_EQ(c["on_fraction"].get<double>(), 3334.0 / 10000.0);
  // Stamps near 1.5e9 s: a double resolves them to 0.24 us, and so the span.
  EXPECT_NEAR(c["span_s"].get<double>(), 9999 * 10e-6, 3e-7);
  EXPECT_EQ(c["format"].get<std::string>(), "ROS bag dvs_msgs/EventArray");
}

TEST(NoiseReport, FittedPresetsMatchTheirSensorsWithinAFactorOf1p5) {
  if (!haveTools()) GTEST_SKIP() << "tools not built";
  if (!esvio::test::haveSharedData()) GTEST_SKIP() << "../shared/data absent";
  const fs::path dir = esvio::test::scratchDir();
  const std::string traj = staticTrajectory(dir);
  const std::pair<const char*, const char*> pairs[] = {
      {"prophesee_gen3", "prophesee_gen3_evt2_sample.raw"},
      {"dvxplorer", "dvxplorer_sample.aedat4"}};
  for (const auto& pair : pairs) {
    // Not a structured binding: clang 14 cannot capture those in the lambda below.
    const char* preset = pair.first;
    const char* file = pair.second;
    const nlohmann::json real = report(
        {"--events", (esvio::test::sharedData() / "events" / file).string()}, dir)["cameras"][0];
    const fs::path ds = dir / preset;
    const tp::ToolResult sim =
        tp::runTool("esvio_sim",
                    {"--scene", (esvio::test::sourceDir() / "scenes/desk.yaml").string(), "--rig",
                     "rpg", "--trajectory", traj, "--duration", "2", "--noise", preset, "--seed",
                     "1", "--quiet", "--supersampling", "1", "--out", ds.string()},
                    dir);
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const nlohmann::json simulated = report({"--events", ds.string()}, dir)["cameras"][0];
    auto within = [&](double a, double b, const char* what) {
      EXPECT_GT(a, 0.0) << preset << " " << what;
      EXPECT_LE(std::max(a, b) / std::min(a, b), 1.5)
          << preset << " " << what << ": " << a << " vs " << b;
    };
    within(simulated["background_rate_hz"].get<double>(), real["background_rate_hz"].get<double>(),
           "background rate");
    within(simulated["isolated_on_fraction"].get<double>(),
           real["isolated_on_fraction"].get<double>(), "ON share of the background");
    within(simulated["hot_pixels"]["fraction"].get<double>(),
           real["hot_pixels"]["fraction"].get<double>(), "hot-pixel fraction");
    within(simulated["hot_pixels"]["median_rate_hz"].get<double>(),
           real["hot_pixels"]["median_rate_hz"].get<double>(), "hot-pixel rate");
  }
}
