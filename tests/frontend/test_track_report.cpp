// esvio_track_report end to end: a short dataset written in-process, scored by the built tool.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "simulator/sim/dataset_writer.h"
#include "tests/simulation/sim_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace test = esvio::test;
namespace fs = std::filesystem;

namespace {
const fs::path kTool = fs::path(ESVIO_TOOLS_DIR) / "esvio_track_report";

int run(const std::string& args, const fs::path& log) {
  const std::string cmd = kTool.string() + " " + args + " > " + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

TEST(TrackReport, ScoresASimulatedDatasetAgainstGroundTruth) {
  if (!fs::exists(kTool)) GTEST_SKIP() << "esvio_track_report not built";
  const fs::path dir = test::scratchDir();
  const fs::path scene_yaml = sim::fixture::writeRoomScene(dir);
  const render::Scene scene = render::Scene::load(scene_yaml);
  sim::SimulationOptions opt = sim::fixture::shortRunOptions(0.4, 8);
  sim::noisePreset("default", &opt.noise);
  sim::eventGeneratorPreset("default", &opt.events);
  opt.sampling.max_rate_hz = 2000.0;  // see test_frontend_sim.cpp
  sim::Se3Spline traj = sim::makeTrajectory("handheld", sim::motionRegionOf(scene), opt.rig, 1.0, 8);
  opt.t_start = traj.t0();
  const fs::path out = dir / "dataset";
  {
    sim::Simulation simulation(opt, scene, traj);
    sim::DatasetWriter writer(out.string(), opt.rig, sim::DatasetWriterOptions{});
    sim::SimPacket p;
    while (simulation.next(&p)) writer.write(p);
    writer.finish(simulation.trajectory(), opt.t_start, simulation.tEnd(),
                  io::MetaMap{{"scene", scene_yaml.string()}, {"noise.name", std::string("default")}});
  }
  const fs::path json = dir / "report.json", samples = dir / "samples.csv";
  ASSERT_EQ(run("--dataset " + out.string() + " --json " + json.string() + " --samples " +
                    samples.string(),
                dir / "log.txt"),
            0)
      << slurp(dir / "log.txt");
  const std::string log = slurp(dir / "log.txt");
  EXPECT_NE(log.find("temporal error mean [px]"), std::string::npos) << log;
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  EXPECT_TRUE(j.at("ground_truth").get<bool>());
  EXPECT_GE(j.at("frames").get<int>(), 10);
  EXPECT_GT(j.at("temporal_error").at("n").get<int>(), 200);
  EXPECT_LT(j.at("temporal_error").at("mean").get<double>(), 1.0);
  EXPECT_GT(j.at("stereo").at("precision").get<double>(), 0.95);
  EXPECT_GT(j.at("features_per_frame").get<double>(), 30.0);
  // "default" noise is ~0.1 Hz/px: almost all activity near features is signal.
  EXPECT_LT(j.at("noise_fraction").at("near_features").get<double>(), 0.05);

  // --samples: one row per scored sample; their counts and the temporal mean are the JSON's.
  std::istringstream csv(slurp(samples));
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line, "# frame,id,age,kind,u,v,ex,ey");
  int temporal = 0, stereo = 0;
  double sum = 0.0;
  while (std::getline(csv, line)) {
    std::istringstream row(line);
    std::string frame, id, age, kind, u, v, ex, ey;
    ASSERT_TRUE(std::getline(row, frame, ',') && std::getline(row, id, ',') &&
                std::getline(row, age, ',') && std::getline(row, kind, ',') &&
                std::getline(row, u, ',') && std::getline(row, v, ',') &&
                std::getline(row, ex, ',') && std::getline(row, ey, ','))
        << line;
    if (kind == "temporal") {
      ++temporal;
      EXPECT_GE(std::stoi(age), 2) << line;
      sum += std::hypot(std::stod(ex), std::stod(ey));
    } else {
      ASSERT_EQ(kind, "stereo") << line;
      ++stereo;
    }
  }
  EXPECT_EQ(temporal, j.at("temporal_error").at("n").get<int>());
  EXPECT_EQ(stereo, j.at("stereo").at("n").get<int>());
  // The CSV rounds each component to 1e-4 px.
  EXPECT_NEAR(sum / temporal, j.at("temporal_error").at("mean").get<double>(), 1e-3);
}

TEST(TrackReport, BadInputGivesOneLineError) {
  if (!fs::exists(kTool)) GTEST_SKIP() << "esvio_track_report not built";
  const fs::path dir = test::scratchDir();
  EXPECT_EQ(run("--dataset " + (dir / "missing").string(), dir / "log.txt"), 1);
  const std::string log = slurp(dir / "log.txt");
  EXPECT_NE(log.find("esvio_track_report: error: "), std::string::npos) << log;
  EXPECT_NE(log.find("missing"), std::string::npos) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
}

TEST(TrackReport, UnknownOrBadOptionOverrideGivesOneLineError) {
  if (!fs::exists(kTool)) GTEST_SKIP() << "esvio_track_report not built";
  const fs::path dir = test::scratchDir();
  // Options are parsed before the dataset is opened, so no dataset is needed.
  // Names: any frontend.* config key, with or without the "tracker." part when unique.
  for (const char* set :
       {"no_such_option=1", "fb_threshold=abc", "fb_threshold", "tracker.klt_window=21.5",
        "tracker.undistort=maybe", "mode=fast", "stereo_depth_change=nan"}) {
    EXPECT_EQ(run("--dataset " + dir.string() + " --set " + std::string(set), dir / "log.txt"), 1) << set;
    const std::string log = slurp(dir / "log.txt");
    EXPECT_NE(log.find("esvio_track_report: error: --set"), std::string::npos) << log;
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  }
  // A valid name with an invalid value is caught by the options' validate().
  EXPECT_EQ(run("--dataset " + dir.string() + " --set fb_threshold=-1", dir / "log.txt"), 1);
  EXPECT_NE(slurp(dir / "log.txt").find("fb_threshold"), std::string::npos);
}
