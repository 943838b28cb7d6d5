#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/trajectory_io.h"
#include "simulator/events/event_label.h"
#include "simulator/sim/dataset_writer.h"
#include "tests/simulation/sim_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
using namespace esvio::sim;
namespace test = esvio::test;
namespace fs = std::filesystem;

namespace {
struct SimRun {
  std::array<core::EventArray, 2> events;
  std::array<std::vector<uint8_t>, 2> labels;
  std::vector<core::ImuSample> imu;
  std::vector<ImuBias> imu_bias;
  ImuSynthResult imu_reference;  ///< simulateImu of the same options and trajectory: all at once
  std::vector<double> render_times;
};

SimRun simulate(const fs::path& scene_yaml, const SimulationOptions& opt, uint64_t traj_seed) {
  const render::Scene scene = render::Scene::load(scene_yaml);
  Se3Spline traj =
      makeTrajectory("handheld", motionRegionOf(scene), opt.rig, opt.duration + 0.5, traj_seed);
  SimulationOptions o = opt;
  o.t_start = traj.t0();
  Simulation sim(o, scene, traj);
  SimRun run;
  run.imu_reference = simulateImu(o, traj);
  SimPacket p;
  double last_end = o.t_start;
  while (sim.next(&p)) {
    EXPECT_DOUBLE_EQ(p.t_begin, last_end);  // contiguous intervals
    const double min_rate = o.interpolation == Interpolation::kMotionCompensated
                                ? o.warpMinRateHz()
                                : o.sampling.min_rate_hz;
    EXPECT_LE(p.t_end - p.t_begin, 1.0 / min_rate + 1e-12);
    last_end = p.t_end;
    run.render_times.push_back(p.t_end);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(p.events[i].size(), p.labels[i].size());
      run.events[i].append(p.events[i]);
      run.labels[i].insert(run.labels[i].end(), p.labels[i].begin(), p.labels[i].end());
    }
    run.imu.insert(run.imu.end(), p.imu.begin(), p.imu.end());
    run.imu_bias.insert(run.imu_bias.end(), p.imu_bias.begin(), p.imu_bias.end());
  }
  EXPECT_DOUBLE_EQ(last_end, o.t_start + o.duration);
  return run;
}
}  // namespace

namespace {
// Both cameras' events and labels equal, bit for bit.
void expectSameEvents(const SimRun& a, const SimRun& b) {
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(a.events[i].t, b.events[i].t);
    EXPECT_EQ(a.events[i].x, b.events[i].x);
    EXPECT_EQ(a.events[i].y, b.events[i].y);
    EXPECT_EQ(a.events[i].p, b.events[i].p);
    EXPECT_EQ(a.labels[i], b.labels[i]);
  }
}
}  // namespace

TEST(Simulation, StreamIsOrderedLabelledAndComplete) {
  const auto dir = test::scratchDir();
  SimulationOptions opt = fixture::shortRunOptions(0.3, 5);
  noisePreset("noisy", &opt.noise);
  const SimRun run = simulate(fixture::writeRoomScene(dir), opt, 3);
  for (int i = 0; i < 2; ++i) {
    const core::EventArray& e = run.events[i];
    ASSERT_GT(e.size(), 1000u) << "camera " << i;
    for (size_t k = 1; k < e.size(); ++k) ASSERT_LE(e.t[k - 1], e.t[k]) << "camera " << i;
    std::array<size_t, kNumEventLabels> n{};
    size_t on = 0;
    for (size_t k = 0; k < e.size(); ++k) {
      ASSERT_LT(e.x[k], 160);
      ASSERT_LT(e.y[k], 120);
      n[run.labels[i][k]]++;
      on += e.p[k] > 0;
    }
    EXPECT_GT(n[0], 500u);  // signal
    // Shot noise of the "noisy" preset: 1 Hz/px x (1 + 3 (1 - I)) over 19200 px for 0.3 s,
    // minus 1 % drops: between 0.99 * 5760 (all bright) and 0.99 * 23040 (all dark).
    EXPECT_GT(n[1], 5300u);
    EXPECT_LT(n[1], 23300u);
    EXPECT_GT(on, e.size() / 5);  // both polarities
    EXPECT_LT(on, e.size() * 4 / 5);
  }
  // IMU at 1 kHz over [t0, t0 + 0.3] inclusive.
  ASSERT_EQ(run.imu.size(), 301u);
  for (size_t k = 1; k < run.imu.size(); ++k)
    EXPECT_NEAR(run.imu[k].t - run.imu[k - 1].t, 1e-3, 1e-9);
  // Synthesised as the simulation goes (ImuStream), sample for sample what synthesising the whole
  // run at once gives: same times, rates, forces and biases, bit for bit, across the intervals.
  ASSERT_EQ(run.imu_reference.samples.size(), run.imu.size());
  ASSERT_EQ(run.imu_bias.size(), run.imu.size());
  for (size_t k = 0; k < run.imu.size(); ++k) {
    EXPECT_EQ(run.imu[k].t, run.imu_reference.samples[k].t) << k;
    EXPECT_EQ(run.imu[k].w, run.imu_reference.samples[k].w) << k;
    EXPECT_EQ(run.imu[k].a, run.imu_reference.samples[k].a) << k;
    EXPECT_EQ(run.imu_bias[k].bg, run.imu_reference.biases[k].bg) << k;
    EXPECT_EQ(run.imu_bias[k].ba, run.imu_reference.biases[k].ba) << k;
  }
  EXPECT_GT(run.render_times.size(), 60u);  // >= 200 Hz minimum rate
}

TEST(Simulation, SameSeedIsBitIdenticalOtherSeedDiffers) {
  const auto dir = test::scratchDir();
  const fs::path scene = fixture::writeRoomScene(dir);
  SimulationOptions opt = fixture::shortRunOptions(0.1, 9);
  noisePreset("default", &opt.noise);
  eventGeneratorPreset("default", &opt.events);
  const SimRun a = simulate(scene, opt, 4), b = simulate(scene, opt, 4);
  opt.seed = 10;
  const SimRun c = simulate(scene, opt, 4);
  expectSameEvents(a, b);
  for (int i = 0; i < 2; ++i) EXPECT_NE(a.events[i].t, c.events[i].t);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (size_t k = 0; k < a.imu.size(); ++k) {
    EXPECT_EQ(a.imu[k].a, b.imu[k].a);
    EXPECT_EQ(a.imu[k].w, b.imu[k].w);
  }
}

// One camera's events are made on a worker thread while the other is rendered (threads = 2, the
// default); the stream must not depend on it, in either interpolation mode. With the warp and
// no per-event threshold noise ("default" pixels) the threads share the cameras' row bands.
TEST(Simulation, ThreadCountDoesNotChangeTheStream) {
  const auto dir = test::scratchDir();
  const fs::path scene = fixture::writeRoomScene(dir);
  for (const auto& [mode, pixels] : {std::pair{Interpolation::kMotionCompensated, "noisy"},
                                     std::pair{Interpolation::kMotionCompensated, "default"},
                                     std::pair{Interpolation::kLinear, "noisy"}}) {
    SCOPED_TRACE(pixels);
    SimulationOptions opt = fixture::shortRunOptions(0.05, 3);
    noisePreset("noisy", &opt.noise);
    eventGeneratorPreset(pixels, &opt.events);
    opt.interpolation = mode;
    opt.threads = 1;
    const SimRun a = simulate(scene, opt, 2);
    opt.threads = 2;
    const SimRun b = simulate(scene, opt, 2);
    for (int i = 0; i < 2; ++i) ASSERT_GT(a.events[i].size(), 500u);
    expectSameEvents(a, b);
  }
}

// The warped samples' spacing (SimulationOptions::mc_sample_pixel_motion): 0 means 0.33 px with
// half-pixel images (an even supersampling) along curved paths, 0.25 px along straight ones, and
// sampling.max_pixel_motion without half-pixel images, bit for bit the same as that value given
// explicitly; another spacing changes the stream; a negative one is refused. The renders'
// spacing follows the paths likewise (12 / 8 px).
TEST(Simulation, WarpSampleSpacingDefaultsAndChangesTheStream) {
  const auto dir = test::scratchDir();
  const fs::path scene = fixture::writeRoomScene(dir);
  SimulationOptions opt = fixture::shortRunOptions(0.05, 3);
  eventGeneratorPreset("default", &opt.events);
  opt.interpolation = Interpolation::kMotionCompensated;
  opt.render.supersampling = 1;
  EXPECT_EQ(opt.warpSamplePixelMotion(), opt.sampling.max_pixel_motion);
  opt.render.supersampling = 2;
  ASSERT_TRUE(opt.usesHalfPixels());
  ASSERT_TRUE(opt.warp_curved_paths);
  EXPECT_EQ(opt.warpSamplePixelMotion(), 0.33);
  EXPECT_EQ(opt.warpRenderPixelMotion(), 12.0);
  opt.warp_curved_paths = false;
  EXPECT_EQ(opt.warpSamplePixelMotion(), 0.25);
  EXPECT_EQ(opt.warpRenderPixelMotion(), 8.0);
  opt.warp_curved_paths = true;
  const SimRun automatic = simulate(scene, opt, 2);
  opt.mc_sample_pixel_motion = 0.33;
  const SimRun same = simulate(scene, opt, 2);
  opt.mc_sample_pixel_motion = 0.1;
  const SimRun dense = simulate(scene, opt, 2);
  for (int i = 0; i < 2; ++i) ASSERT_GT(automatic.events[i].size(), 500u);
  expectSameEvents(automatic, same);
  for (int i = 0; i < 2; ++i) EXPECT_NE(automatic.events[i].t, dense.events[i].t);
  opt.mc_sample_pixel_motion = -0.25;
  EXPECT_NE(opt.validate().find("mc_sample_pixel_motion"), std::string::npos);
}

TEST(Simulation, DatasetWriterOutputReadsBackExactly) {
  const auto dir = test::scratchDir();
  const fs::path scene_yaml = fixture::writeRoomScene(dir);
  const render::Scene scene = render::Scene::load(scene_yaml);
  SimulationOptions opt = fixture::shortRunOptions(0.2, 21);
  noisePreset("default", &opt.noise);
  Se3Spline traj = makeTrajectory("handheld", motionRegionOf(scene), opt.rig, 1.0, 2);
  opt.t_start = traj.t0();
  Simulation sim(opt, scene, traj);
  const std::string out = (dir / "dataset").string();
  DatasetWriter writer(out, opt.rig, DatasetWriterOptions{});
  std::array<core::EventArray, 2> all;
  std::array<std::vector<uint8_t>, 2> all_labels;
  std::vector<core::ImuSample> imu;
  SimPacket p;
  while (sim.next(&p)) {
    writer.write(p);
    for (int i = 0; i < 2; ++i) {
      all[i].append(p.events[i]);
      all_labels[i].insert(all_labels[i].end(), p.labels[i].begin(), p.labels[i].end());
    }
    imu.insert(imu.end(), p.imu.begin(), p.imu.end());
    EXPECT_FALSE(fs::exists(out));  // nothing that looks complete before finish()
  }
  writer.finish(sim.trajectory(), opt.t_start, sim.tEnd(), io::MetaMap{{"seed", int64_t{21}}});
  ASSERT_TRUE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));

  const io::DatasetPaths paths = io::DatasetPaths::fromDirectory(out);
  paths.checkComplete();
  for (int i = 0; i < 2; ++i) {
    io::DsecEventReader r(i == 0 ? paths.events_left : paths.events_right, 160, 120);
    ASSERT_EQ(r.size(), all[i].size());
    const core::EventArray back = r.readIndexRange(0, r.size());
    EXPECT_EQ(back.x, all[i].x);
    EXPECT_EQ(back.y, all[i].y);
    EXPECT_EQ(back.p, all[i].p);
    for (size_t k = 0; k < back.size(); ++k)
      ASSERT_NEAR(back.t[k], all[i].t[k], 0.5e-6 + 1e-12);  // microsecond storage
    io::DsecLabelReader lr(i == 0 ? paths.labels_left : paths.labels_right);
    EXPECT_EQ(lr.read(0, lr.size()), all_labels[i]);
  }
  io::ImuCsvReader ir(paths.imu);
  core::ImuSample s;
  size_t n = 0;
  while (ir.next(&s)) {
    ASSERT_LT(n, imu.size());
    EXPECT_EQ(s.t, imu[n].t);
    EXPECT_EQ(s.a, imu[n].a);
    ++n;
  }
  EXPECT_EQ(n, imu.size());
  const core::Trajectory gt = io::readTrajectory(paths.groundtruth);
  ASSERT_EQ(gt.size(), 41u);  // 200 Hz over 0.2 s, both ends
  EXPECT_LT((gt.back().T.p - traj.pose(sim.tEnd()).p).norm(), 1e-9);
  const core::RigCalibration rig = io::readRigCalibration(paths.calib);
  EXPECT_EQ(rig.cam[0].model.intrinsics(), opt.rig.cam[0].model.intrinsics());
  EXPECT_NEAR(rig.baseline(), opt.rig.baseline(), 1e-12);
  EXPECT_EQ(io::readMetaYaml(paths.meta).at("seed"), "21");
}

TEST(Simulation, UnfinishedWriterLeavesNothingAndExistingDatasetIsKept) {
  const auto dir = test::scratchDir();
  core::RigCalibration rig;
  rigPreset("rpg", &rig);
  const std::string out = (dir / "ds").string();
  {
    DatasetWriter w(out, rig, DatasetWriterOptions{});
    SimPacket p;
    p.events[0].push_back(core::Event{0.001, 1, 2, 1});
    p.labels[0].push_back(0);
    w.write(p);
  }  // destroyed without finish(): an interrupted run
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));
  fs::create_directories(out);
  test::writeFile(out, "keep.txt", "precious");
  EXPECT_THROW(DatasetWriter(out, rig, DatasetWriterOptions{}), std::runtime_error);
  EXPECT_TRUE(fs::exists(fs::path(out) / "keep.txt"));
}

TEST(Simulation, RejectsTrajectoryNotCoveringTheRun) {
  const auto dir = test::scratchDir();
  const render::Scene scene = render::Scene::load(fixture::writeRoomScene(dir));
  SimulationOptions opt = fixture::shortRunOptions(5.0, 1);
  Se3Spline traj = makeTrajectory("handheld", motionRegionOf(scene), opt.rig, 1.0, 2);
  opt.t_start = traj.t0();
  EXPECT_THROW(Simulation(opt, scene, traj), std::invalid_argument);
}

TEST(EsvioSimTool, WritesDatasetAndReportsBadInputInOneLine) {
  const auto dir = test::scratchDir();
  const fs::path scene = fixture::writeRoomScene(dir);
  const std::string tool = std::string(ESVIO_TOOLS_DIR) + "/esvio_sim";
  if (!fs::exists(tool)) GTEST_SKIP() << "esvio_sim not built";
  const std::string out = (dir / "ds").string();
  const std::string calib = (dir / "rig.yaml").string();
  io::writeRigCalibration(calib, fixture::smallRig());
  const std::string cmd = tool + " --scene " + scene.string() + " --rig " + calib +
                          " --trajectory handheld --duration 0.05 --noise noisy"
                          " --seed 3 --supersampling 1 --gt-features 20 --quiet --out " +
                          out + " > " + (dir / "log.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  io::DatasetPaths::fromDirectory(out).checkComplete();
  const auto meta = io::readMetaYaml(out + "/meta.yaml");
  EXPECT_EQ(meta.at("noise.name"), "noisy");
  // Ground-truth feature tracks at 20 Hz over 0.05 s: frames at 0, 0.05 -> lines = obs + header.
  std::ifstream gt(out + "/gt_features.csv");
  size_t lines = 0;
  for (std::string l; std::getline(gt, l);) ++lines;
  EXPECT_EQ(std::to_string(lines - 1), meta.at("stats.gt_feature_observations"));
  EXPECT_GT(lines, 50u);
  // Running again without --overwrite refuses and keeps the dataset.
  const std::string again =
      cmd.substr(0, cmd.find(" > ")) + " > " + (dir / "err.txt").string() + " 2>&1";
  EXPECT_NE(std::system(again.c_str()), 0);
  io::DatasetPaths::fromDirectory(out).checkComplete();
  // A bad noise key: non-zero exit, one line naming the file and the key.
  const std::string bad = test::writeFile(dir, "bad.yaml", "noise:\n  shot_rat_hz: 1\n");
  const std::string cmd_bad = tool + " --scene " + scene.string() + " --noise " + bad + " --out " +
                              (dir / "x").string() + " > " + (dir / "bad.txt").string() + " 2>&1";
  EXPECT_NE(std::system(cmd_bad.c_str()), 0);
  std::ifstream in(dir / "bad.txt");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("bad.yaml:noise.shot_rat_hz: unknown key"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(dir / "x"));
}
