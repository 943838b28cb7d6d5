// Unit tests of the pipeline pieces: observation conversion, config file mapping, the
// ground-truth initialiser and the front-end batch cutting (the gt_features.csv reader's tests
// are in tests/io/test_gt_features_csv.cpp).
#include <gtest/gtest.h>

#include <random>

#include "estimator/io/gt_features_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/pipeline/ground_truth_init.h"
#include "estimator/pipeline/odometry.h"
#include "estimator/pipeline/pipeline_config.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"
#include "tools/esvio_run/run_outputs.h"

using namespace esvio;
using namespace esvio::pipeline;
namespace test = esvio::test;

namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(PipelineUnits, TrackedFrameBecomesOneObservationPerCameraWithTheSameId) {
  frontend::TrackedFrame f;
  f.t = 3.25;
  frontend::TrackedFeature a, b;
  a.id = 7;
  a.uv[0] = core::Vec2(10, 20);
  a.uv[1] = core::Vec2(4, 20.5);
  a.has_right = true;
  b.id = 9;
  b.uv[0] = core::Vec2(30, 40);
  b.uv[1] = core::Vec2(99, 99);  // not matched: must not be used
  b.has_right = false;
  f.features = {a, b};
  const auto obs = toObservations(f);
  ASSERT_EQ(obs.size(), 3u);
  EXPECT_EQ(obs[0].id, 7u);
  EXPECT_EQ(obs[0].cam, 0);
  EXPECT_EQ(obs[0].uv, core::Vec2(10, 20));
  EXPECT_EQ(obs[1].id, 7u);
  EXPECT_EQ(obs[1].cam, 1);
  EXPECT_EQ(obs[1].uv, core::Vec2(4, 20.5));
  EXPECT_EQ(obs[2].id, 9u);
  EXPECT_EQ(obs[2].cam, 0);
  for (const auto& o : obs) EXPECT_EQ(o.t, 3.25);
}

// esvio_run's per-frame median (tools/esvio_run/run_outputs.h: core::median, 0 for no frames).
TEST(PipelineUnits, MedianOfOddEvenAndEmpty) {
  EXPECT_EQ(tools::run::median({}), 0.0);
  EXPECT_EQ(tools::run::median({3, 1, 2}), 2.0);
  EXPECT_EQ(tools::run::median({4, 1, 3, 2}), 2.5);
}

// summary.json's "faults" is read out of the --stats blocks (one writer per counter): the filter's
// counters under their --stats names, "log" = fault_log, the per-camera pairs summed.
TEST(PipelineUnits, SummaryFaultsAreTheStatsBlocks) {
  msckf::MsckfStats fs;
  fs.imu_gaps = 2;
  fs.divergences = 3;
  fs.pose_jumps = 1;
  fs.featureless = 4;
  fs.resets = 9;
  fs.fault_log = {"t 1.000000: a", "t 2.000000: b"};
  fs.imu_rejected = 5;
  fs.frames_dropped = 6;
  fs.obs_dropped_invalid = 7;
  fs.frames_imu_only = 8;
  fs.imu_only_max_s = 0.125;
  InputFaults in;
  in.warnings = {"imu.csv: a gap"};
  OdometryStats st;
  st.imu_duplicates = 1;
  st.imu_out_of_order = 10;
  st.imu_non_finite = 100;
  st.frames_capped[0] = 2;
  st.frames_capped[1] = 20;
  st.events_dropped[0] = 3;
  st.events_dropped[1] = 30;
  st.dark_frames[0] = 4;
  st.dark_frames[1] = 40;
  st.frames_deferred = 11;
  const nlohmann::json m = tools::run::msckfJson(fs), i = tools::run::inputFaultsJson(in),
                       r = tools::run::runFaultsJson(st, {"dark left"});
  EXPECT_EQ(r.at("frames_capped"), nlohmann::json({2, 20}));
  const nlohmann::json f = tools::run::faultsJson(m, i, r);
  const nlohmann::json want = {{"input_warnings", {"imu.csv: a gap"}},
                               {"imu_gaps", 2},
                               {"divergences", 3},
                               {"pose_jumps", 1},
                               {"featureless", 4},
                               {"resets", 9},
                               {"log", {"t 1.000000: a", "t 2.000000: b"}},
                               {"imu_rejected", 5},
                               {"frames_dropped", 6},
                               {"obs_dropped_invalid", 7},
                               {"frames_imu_only", 8},
                               {"imu_only_max_s", 0.125},
                               {"run_warnings", {"dark left"}},
                               {"imu_dropped", 111},
                               {"frames_capped", 22},
                               {"events_dropped", 33},
                               {"dark_frames", 44},
                               {"frames_deferred", 11}};
  EXPECT_EQ(f, want) << f.dump(1);
}

TEST(PipelineUnits, ConfigMapsNestedKeysOntoTheOptions) {
  PipelineOptions o;
  RunnerOptions r;
  applyConfigText(
      "features: gt\ninit: groundtruth\noutput_rate: 20\n"
      "frontend:\n  mode: event_count\n  events_per_frame: 5000\n"
      "  tracker: {max_features: 77, undistort: true}\n"
      "msckf:\n  max_clones: 7\n  updater:\n    pixel_sigma: 1.5\n"
      "    triangulator: {max_depth: 33}\n"
      "runner: {event_window: 0.02}\n",
      "cfg.yaml", &o, &r);
  EXPECT_EQ(o.features, FeatureSource::kGtFeatures);
  EXPECT_EQ(o.init, InitMode::kGroundTruth);
  EXPECT_EQ(o.output_rate, 20.0);
  EXPECT_EQ(o.frontend.mode, frontend::FrameMode::kEventCount);
  EXPECT_EQ(o.frontend.events_per_frame, 5000);
  EXPECT_EQ(o.frontend.tracker.max_features, 77);
  EXPECT_TRUE(o.frontend.tracker.undistort);
  EXPECT_EQ(o.msckf.max_clones, 7);
  EXPECT_EQ(o.msckf.updater.pixel_sigma, 1.5);
  EXPECT_EQ(o.msckf.updater.triangulator.max_depth, 33.0);
  EXPECT_EQ(r.event_window, 0.02);
  // Untouched keys keep their values.
  EXPECT_EQ(o.msckf.keyframe.min_parallax_px, msckf::KeyframeOptions().min_parallax_px);
  EXPECT_EQ(o.validate(), "");
}

TEST(PipelineUnits, ConfigErrorsNameTheFileTheKeyAndTheLine) {
  PipelineOptions o;
  RunnerOptions r;
  auto err = [&](const std::string& yaml) {
    return errorOf([&] { applyConfigText(yaml, "opts.yaml", &o, &r); });
  };
  EXPECT_EQ(err("msckf:\n  updater:\n    pixel_sigmaa: 2\n"),
            "opts.yaml:msckf.updater.pixel_sigmaa: unknown key (line 3)");
  EXPECT_EQ(err("frontendd: {frame_rate: 30}\n"), "opts.yaml:frontendd: unknown key (line 1)");
  EXPECT_EQ(err("frontend:\n  frame_rate: fast\n"),
            "opts.yaml:frontend.frame_rate: expected a number, got 'fast' (line 2)");
  EXPECT_EQ(err("frontend:\n  tracker: 3\n"),
            "opts.yaml:frontend.tracker: expected a map of options (line 2)");
  EXPECT_EQ(err("msckf:\n  max_clones: [1, 2]\n"),
            "opts.yaml:msckf.max_clones: expected an integer (line 2)");
  EXPECT_EQ(err("features: lines\n"),
            "opts.yaml:features: expected events or gt, got 'lines' (line 1)");
  EXPECT_EQ(err("frontend:\n  tracker:\n    stereo: yes\n"),
            "opts.yaml:frontend.tracker.stereo: expected true or false, got 'yes' (line 3)");
  EXPECT_NE(err("a: [1, 2\n").find("opts.yaml:line 2: YAML syntax error"), std::string::npos);
  // runner.* only exists when a RunnerOptions is given.
  EXPECT_EQ(errorOf([&] { applyConfigText("runner: {event_window: 1}\n", "x.yaml", &o, nullptr); }),
            "x.yaml:runner: unknown key (line 1)");
  // An empty value is named at its key's line (yaml-cpp marks the null at the next token).
  EXPECT_EQ(err("msckf:\n  max_clones:\n\n\nfeatures: gt\n"),
            "opts.yaml:msckf.max_clones: expected an integer (line 2)");
  // A missing file names the file.
  EXPECT_EQ(errorOf([&] { applyConfigFile("/nonexistent/o.yaml", &o, &r); }),
            "/nonexistent/o.yaml: cannot open config file: no such file");
}

TEST(PipelineUnits, ConfigValuesReadBackToTheSameOptions) {
  PipelineOptions a;
  a.msckf.updater.pixel_sigma = 0.7;
  a.frontend.tracker.klt_window = 21;
  a.init = InitMode::kGroundTruth;
  RunnerOptions ra;
  ra.imu_lookahead = 0.125;
  std::string yaml;
  for (const auto& [k, v] : configValues(a, ra)) {
    // Dotted keys as one flow map per leaf would need nesting; YAML accepts "a: {b: {c: v}}".
    std::string line, close;
    std::size_t start = 0, dot;
    while ((dot = k.find('.', start)) != std::string::npos) {
      line += k.substr(start, dot - start) + ": {";
      close += "}";
      start = dot + 1;
    }
    yaml += "---\n" + line + k.substr(start) + ": " + v + close + "\n";
  }
  // Apply each document separately (a key may appear in many leaves' maps).
  PipelineOptions b;
  RunnerOptions rb;
  std::size_t pos = 0;
  while ((pos = yaml.find("---\n", pos)) != std::string::npos) {
    const std::size_t next = yaml.find("---\n", pos + 4);
    applyConfigText(
        yaml.substr(pos + 4, next == std::string::npos ? std::string::npos : next - pos - 4),
        "round.yaml", &b, &rb);
    pos = pos + 4;
  }
  EXPECT_EQ(configValues(b, rb), configValues(a, ra));
  EXPECT_EQ(b.msckf.updater.pixel_sigma, 0.7);
  EXPECT_EQ(rb.imu_lookahead, 0.125);
}

TEST(PipelineUnits, OptionsValidateNamesTheNestedField) {
  PipelineOptions o;
  o.msckf.updater.pixel_sigma = -1;
  EXPECT_EQ(o.validate().rfind("msckf.updater.pixel_sigma", 0), 0u) << o.validate();
  o = PipelineOptions();
  o.frontend.frame_rate = 0;
  EXPECT_EQ(o.validate().rfind("frontend.frame_rate", 0), 0u) << o.validate();
  o = PipelineOptions();
  o.output_rate = -1;
  EXPECT_EQ(o.validate().rfind("output_rate", 0), 0u);
  o = PipelineOptions();
  o.groundtruth_init.sigma_velocity = 0;
  EXPECT_EQ(o.validate().rfind("groundtruth_init.sigma_velocity", 0), 0u);
  RunnerOptions r;
  r.event_window = 0;
  EXPECT_EQ(r.validate().rfind("event_window", 0), 0u);
  EXPECT_THROW(Odometry(sim::fixture::smallRig(), o), std::invalid_argument);
}

TEST(PipelineUnits, GtFeatureFrameBecomesTheFilterObservationsAtCameraTime) {
  io::GtFeatureFrame f;
  f.t_imu = 2.5;
  f.obs = {{7, 0, core::Vec2(10, 20), core::Vec2(10.5, 20.5)},
           {7, 1, core::Vec2(4, 20), core::Vec2(4.5, 20.5)},
           {9, 0, core::Vec2(1, 2), core::Vec2(1, 2)}};
  const std::vector<msckf::FeatureObservation> obs = toObservations(f, 2.5 - 0.003);
  ASSERT_EQ(obs.size(), 3u);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    EXPECT_EQ(obs[i].id, f.obs[i].id) << i;
    EXPECT_EQ(obs[i].cam, f.obs[i].cam) << i;
    EXPECT_EQ(obs[i].uv, f.obs[i].uv) << i;  // the noisy pixel, not uv_true
    EXPECT_EQ(obs[i].t, 2.5 - 0.003) << i;
  }
}

TEST(PipelineUnits, GroundTruthInitGivesPoseVelocityAndBiases) {
  // Constant velocity (1, -2, 0.5) m/s and a constant yaw rate, sampled at 200 Hz.
  core::Trajectory gt;
  const core::Vec3 v(1.0, -2.0, 0.5);
  for (int k = 0; k <= 400; ++k) {
    const double t = 5.0 + k * 0.005;
    gt.push_back({t, core::Pose(core::expQuat(core::Vec3(0, 0, 0.3 * (t - 5.0))),
                                core::Vec3(0.1, 0.2, 0.3) + v * (t - 5.0))});
  }
  std::vector<BiasSample> bias(2);
  bias[0].t = 5.0;
  bias[0].bg = core::Vec3(1e-3, 0, 0);
  bias[1].t = 6.0;
  bias[1].bg = core::Vec3(2e-3, 0, 0);
  GroundTruthInitOptions opt;
  GroundTruthInitializer init(gt, bias, opt);
  msckf::ImuState x;
  msckf::Mat15 P0;
  ASSERT_TRUE(init.stateAt(5.5123, &x, &P0));
  EXPECT_EQ(x.t, 5.5123);
  EXPECT_LT((x.v_IinG - v).norm(), 1e-9);
  EXPECT_LT((x.p_IinG - (core::Vec3(0.1, 0.2, 0.3) + v * 0.5123)).norm(), 1e-9);
  EXPECT_NEAR(x.q_ItoG.angularDistance(core::expQuat(core::Vec3(0, 0, 0.3 * 0.5123))), 0.0, 1e-9);
  EXPECT_EQ(x.bg.x(), 1e-3);
  EXPECT_EQ(P0(0, 0), opt.sigma_theta * opt.sigma_theta);
  EXPECT_EQ(P0(8, 8), opt.sigma_velocity * opt.sigma_velocity);
  // One-sided at the very start, still exact for constant velocity.
  ASSERT_TRUE(init.stateAt(5.0, &x, &P0));
  EXPECT_LT((x.v_IinG - v).norm(), 1e-9);
  ASSERT_TRUE(init.stateAt(6.5, &x, &P0));
  EXPECT_EQ(x.bg.x(), 2e-3);
  EXPECT_FALSE(init.stateAt(4.9, &x, &P0));
  EXPECT_FALSE(init.stateAt(7.1, &x, &P0));
}

// The Odometry cuts event batches at the frame times to time the time-surface update and the
// tracking apart; the frames must be exactly those of one EventFrontend::process per batch.
TEST(PipelineUnits, CuttingBatchesAtFrameTimesChangesNoFrame) {
  const core::RigCalibration rig = sim::fixture::smallRig();
  // Edges of bright squares drifting right at 200 px/s, both cameras (the right one shifted):
  // enough structure for corners and tracks.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  auto makeEvents = [&](double t0, double t1, int shift) {
    core::EventArray a;
    const double t1_us = std::round(t1 * 1e6);  // events stay inside [t0, t1)
    for (double t = t0; t < t1; t += 2e-4) {
      const double off = 200.0 * t;
      for (int s = 0; s < 6; ++s) {
        const int x0 = static_cast<int>(std::fmod(20 + 25 * s + off, 150.0)) - shift;
        const int y0 = 15 + 15 * (s % 4);
        for (int d = 0; d < 12; ++d) {
          const int xs[4] = {x0 + d, x0 + d, x0, x0 + 12};
          const int ys[4] = {y0, y0 + 12, y0 + d, y0 + d};
          for (int k = 0; k < 4; ++k)
            if (xs[k] >= 0 && xs[k] < 160 && ys[k] >= 0 && ys[k] < 120 && U(rng) < 0.3)
              a.push_back({std::min(std::round((t + 1e-4 * U(rng)) * 1e6), t1_us - 1.0) / 1e6,
                           static_cast<uint16_t>(xs[k]), static_cast<uint16_t>(ys[k]),
                           static_cast<int8_t>(1)});
        }
      }
    }
    std::vector<size_t> idx(a.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::stable_sort(idx.begin(), idx.end(), [&](size_t i, size_t j) { return a.t[i] < a.t[j]; });
    core::EventArray s;
    for (size_t i : idx) s.push_back({a.t[i], a.x[i], a.y[i], a.p[i]});
    return s;
  };
  PipelineOptions opt = PipelineOptions::defaultsFor(rig);
  opt.frontend.frame_rate = 40.0;
  Odometry odo(rig, opt);
  std::vector<std::pair<double, std::vector<msckf::FeatureObservation>>> seen;
  odo.setFrameObserver(
      [&](double t, const std::vector<msckf::FeatureObservation>& o) { seen.emplace_back(t, o); });
  frontend::EventFrontend fe(rig, opt.frontend);
  std::vector<frontend::TrackedFrame> ref;
  const double window = 0.013;  // not a multiple of the frame period
  for (int k = 0; k < 40; ++k) {
    const double ta = 1.0 + k * window, tb = ta + window;
    const core::EventArray l = makeEvents(ta, tb, 0), r = makeEvents(ta, tb, 6);
    odo.feedEvents(l, r, tb - 0.5e-6);
    for (auto& f : fe.process(l, r, tb - 0.5e-6)) ref.push_back(f);
  }
  ASSERT_GE(ref.size(), 18u);
  ASSERT_EQ(seen.size(), ref.size());
  size_t total = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(seen[i].first, ref[i].t);
    const auto expect = toObservations(ref[i]);
    ASSERT_EQ(seen[i].second.size(), expect.size()) << "frame " << i;
    for (size_t j = 0; j < expect.size(); ++j) {
      EXPECT_EQ(seen[i].second[j].id, expect[j].id);
      EXPECT_EQ(seen[i].second[j].cam, expect[j].cam);
      EXPECT_EQ(seen[i].second[j].uv, expect[j].uv);
    }
    total += expect.size();
  }
  EXPECT_GT(total, 100u);  // the comparison is about real tracks, not empty frames
  // One events and one tracking time per frame; the frames were not fed IMU, so none reached
  // the filter.
  EXPECT_EQ(odo.timing().events_ms.size(), ref.size());
  EXPECT_EQ(odo.timing().tracking_ms.size(), ref.size());
  EXPECT_EQ(odo.stats().frames_to_filter, 0u);
  // (a) holds the whole time-surface work, recording and rendering, as the front-end timed it
  // (rendering happens in the calls that make frames, which were all (b) before); (b) the rest.
  const ModuleTiming& tm = odo.timing();
  const double surfaces = odo.frontend()->surfaceSeconds();
  EXPECT_GT(surfaces, 0.0);
  EXPECT_GE(tm.events_total_s, surfaces * (1.0 - 1e-12));
  EXPECT_GT(tm.tracking_total_s, 0.0);
  double a_ms = 0.0, b_ms = 0.0;
  for (std::size_t i = 0; i < tm.events_ms.size(); ++i) {
    a_ms += tm.events_ms[i];
    b_ms += tm.tracking_ms[i];
  }
  EXPECT_NEAR(b_ms, 1e3 * tm.tracking_total_s, 1e-6);
  EXPECT_LE(a_ms, 1e3 * tm.events_total_s + 1e-6);  // after the last frame: not in a row
  EXPECT_THROW(odo.feedEvents(core::EventArray(), core::EventArray(), 1.0), std::invalid_argument);
}

TEST(PipelineUnits, OutOfOrderFeedsAreRejectedOrDropped) {
  PipelineOptions opt = PipelineOptions::defaultsFor(sim::fixture::smallRig());
  opt.features = FeatureSource::kGtFeatures;
  Odometry odo(sim::fixture::smallRig(), opt);
  core::ImuSample m;
  m.t = 1.0;
  m.a = core::Vec3(0, 0, 9.81);
  odo.feedImu(m);
  // IMU samples that repeat or go back in time are a sensor fault, not a caller's mistake:
  // dropped and counted (tests/pipeline/test_run_faults.cpp); frames and events still throw.
  odo.feedImu(m);
  m.t = 0.5;
  odo.feedImu(m);
  EXPECT_EQ(odo.stats().imu_duplicates, 1u);
  EXPECT_EQ(odo.stats().imu_out_of_order, 1u);
  EXPECT_EQ(odo.stats().imu_samples, 1u);
  odo.feedFeatureFrame(0.5, {});
  EXPECT_THROW(odo.feedFeatureFrame(0.5, {}), std::invalid_argument);
  EXPECT_THROW(odo.feedEvents(core::EventArray(), core::EventArray(), 1.0), std::logic_error);
}

// gt_points.csv (esvio_sim --gt-features): read exactly; a bad row is named by file and line.
TEST(RunOutputs, GtPointsCsvIsReadAndBadRowsAreNamed) {
  const auto dir = esvio::test::scratchDir();
  const std::string good =
      esvio::test::writeFile(dir, "good.csv", "id,x,y,z\n0,1.5,-2,0.25\n7,0,0,3\n");
  const auto pts = esvio::tools::run::readGtPointsCsv(good);
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts.at(0), esvio::core::Vec3(1.5, -2.0, 0.25));
  EXPECT_EQ(pts.at(7), esvio::core::Vec3(0.0, 0.0, 3.0));
  for (const auto& [name, text, needle] : std::vector<std::array<std::string, 3>>{
           {"noheader.csv", "0,1,2,3\n", "good.csv"},
           {"nan.csv", "id,x,y,z\n0,1,2,3\n1,nan,2,3\n", ":3"},
           {"short.csv", "id,x,y,z\n0,1,2\n", ":2"},
           {"twice.csv", "id,x,y,z\n4,1,2,3\n4,1,2,3\n", "id given twice"},
           {"empty.csv", "", "empty file"}}) {
    const std::string path = esvio::test::writeFile(dir, name, text);
    try {
      esvio::tools::run::readGtPointsCsv(path);
      ADD_FAILURE() << name << ": no error";
    } catch (const esvio::io::InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(name), std::string::npos) << what;
      if (needle != "good.csv") {
        EXPECT_NE(what.find(needle), std::string::npos) << what;
      }
    }
  }
}
