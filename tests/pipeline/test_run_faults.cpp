// Sensor faults during a run, injected into small simulated room datasets (the 160 x 120 rig):
// an IMU gap, a camera blacked out, event bursts, repeated / late / NaN IMU samples. Each must
// leave no crash and no NaN pose, be counted in the stats (exactly where the fault is), and the
// estimate after it must be back within a stated ATE bound.
//
// The bounds were chosen on seed 1 (the measured values are in each test's comments) and then
// checked, unchanged, on seed 2: ESVIO_FAULT_SEED=2 ctest -R RunFaults. They are the measured
// value times a margin, never tuned to pass.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <random>

#include "estimator/eval/evaluator.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/gt_features_csv.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/trajectory_io.h"
#include "estimator/pipeline/dataset_runner.h"
#include "estimator/pipeline/ground_truth_init.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace test = esvio::test;
namespace tp = esvio::test::pipeline;
namespace fs = std::filesystem;

namespace {

// ATE bounds [m]: the seed-1 value x 3 on the gt tracks, x 4 on events (the KLT on 160 x 120
// time surfaces varies with floating-point detail across platforms), rounded up. Seed 2 (checked
// with these bounds unchanged): gap 0.0038, repeated / late 0.0111, NaN 0.0110, left dark 0.0036,
// right dark 0.0088, bursts 0.0118 m.
constexpr double kGapAteBound = 0.02;        // seed 1: 0.0061 m after the gap
constexpr double kImuStreamAteBound = 0.06;  // seed 1: 0.0186 / 0.0187 m (no fault 0.0186 m)
constexpr double kBlackoutAteBound = 0.025;  // seed 1: left 0.0041, right 0.0051 m after it
constexpr double kBurstAteBound = 0.02;      // seed 1: 0.0047 m after the last burst

uint64_t seed() {
  const char* s = std::getenv("ESVIO_FAULT_SEED");
  return s ? std::strtoull(s, nullptr, 10) : 1;
}

struct Result {
  core::Trajectory traj;
  pipeline::OdometryStats st;
  msckf::MsckfStats fs;
  pipeline::InputFaults input;
  std::vector<std::string> warnings;
};

pipeline::PipelineOptions options(const core::RigCalibration& rig, bool events) {
  pipeline::PipelineOptions o = pipeline::PipelineOptions::defaultsFor(rig);
  o.features = events ? pipeline::FeatureSource::kEvents : pipeline::FeatureSource::kGtFeatures;
  o.init = pipeline::InitMode::kGroundTruth;
  return o;
}

// The dataset through DatasetRunner (the files as they are on disk), started at the ground truth.
Result runDataset(const fs::path& ds, bool events) {
  const core::RigCalibration rig = pipeline::readDatasetRig(ds.string());
  const pipeline::PipelineOptions opt = options(rig, events);
  pipeline::DatasetRunner runner(ds.string(), rig, opt);
  pipeline::Odometry odo(rig, opt);
  runner.run(odo);
  return {odo.trajectory(), odo.stats(), odo.filter().stats(), runner.inputFaults(),
          odo.faultWarnings()};
}

std::vector<core::ImuSample> readImu(const fs::path& ds) {
  std::vector<core::ImuSample> v;
  io::ImuCsvReader r((ds / "imu.csv").string());
  for (core::ImuSample m; r.next(&m);) v.push_back(m);
  return v;
}

// The gt tracks of the dataset with the IMU stream given (faults injected at the stream level,
// which imu.csv cannot hold: its reader refuses them), fed as DatasetRunner feeds them: IMU up
// to 50 ms past each frame, then the frame.
Result runGtWithImu(const fs::path& ds, const std::vector<core::ImuSample>& imu,
                    const std::function<bool(double t_imu)>& blind = {}) {
  const core::RigCalibration rig = pipeline::readDatasetRig(ds.string());
  const pipeline::PipelineOptions opt = options(rig, false);
  pipeline::Odometry odo(rig, opt);
  odo.setGroundTruthInitializer(std::make_shared<pipeline::GroundTruthInitializer>(
      io::readTrajectory((ds / "groundtruth.txt").string()),
      pipeline::readImuBiasCsv((ds / "imu_bias.csv").string()), opt.groundtruth_init));
  io::GtFeatureCsvReader frames(pipeline::gtFeaturesPath(ds.string()));
  std::size_t k = 0;
  for (io::GtFeatureFrame f; frames.next(&f);) {
    // !(t > limit): a NaN time goes in with its neighbours.
    while (k < imu.size() && !(imu[k].t > f.t_imu + 0.05)) odo.feedImu(imu[k++]);
    if (blind && blind(f.t_imu)) f.obs.clear();  // a frame without any feature
    const double t_cam = f.t_imu - rig.timeshift_cam_imu;
    odo.feedFeatureFrame(t_cam, pipeline::toObservations(f, t_cam));
  }
  while (k < imu.size()) odo.feedImu(imu[k++]);
  odo.finish();
  return {odo.trajectory(), odo.stats(), odo.filter().stats(), {}, odo.faultWarnings()};
}

void expectFinite(const core::Trajectory& traj) {
  ASSERT_FALSE(traj.empty());
  for (const core::StampedPose& p : traj) {
    ASSERT_TRUE(std::isfinite(p.t));
    ASSERT_TRUE(p.T.p.allFinite()) << "t " << p.t;
    ASSERT_TRUE(p.T.q.coeffs().allFinite()) << "t " << p.t;
  }
}

// ATE (RMSE after SE(3) alignment, evo's -a) of the poses with t >= t_from (IMU clock).
double ate(const fs::path& ds, const core::Trajectory& est, double t_from = -1e300) {
  const core::Trajectory gt = io::readTrajectory((ds / "groundtruth.txt").string());
  core::Trajectory part;
  for (const core::StampedPose& p : est)
    if (p.t >= t_from) part.push_back(p);
  return eval::evaluate(gt, part).ate.trans.rmse;
}

// Rewrites a camera's event file through fn (times in seconds, kept sorted by the caller).
void rewriteEvents(const fs::path& file, int width, int height,
                   const std::function<void(core::EventArray*)>& fn) {
  core::EventArray ev;
  {
    io::DsecEventReader r(file.string(), width, height);
    ev = r.readIndexRange(0, r.size());
  }
  fn(&ev);
  io::DsecEventWriter::Options o;
  o.width = width;
  o.height = height;
  o.compression = io::H5Compression::kNone;
  fs::remove(file);
  io::DsecEventWriter w(file.string(), o);
  w.append(ev);
  w.close();
}

core::EventArray withoutSpan(const core::EventArray& ev, double t0, double t1) {
  core::EventArray out;
  for (std::size_t i = 0; i < ev.size(); ++i)
    if (!(ev.t[i] >= t0 && ev.t[i] < t1)) out.push_back(ev[i]);
  return out;
}

// ev plus n events at uniformly random pixels and times in [t0, t1) (whole microseconds, as the
// files store them), merged in time order (stable: file events first at equal times).
core::EventArray withNoise(const core::EventArray& ev, double t0, double t1, std::size_t n,
                           int width, int height, uint64_t rng_seed) {
  std::mt19937_64 rng(rng_seed);
  std::uniform_real_distribution<double> t(t0, t1);
  std::uniform_int_distribution<int> x(0, width - 1), y(0, height - 1), p(0, 1);
  std::vector<core::Event> extra(n);
  for (core::Event& e : extra)
    e = {std::round(t(rng) * 1e6) / 1e6, static_cast<uint16_t>(x(rng)),
         static_cast<uint16_t>(y(rng)), static_cast<int8_t>(p(rng) ? 1 : -1)};
  std::stable_sort(extra.begin(), extra.end(),
                   [](const core::Event& a, const core::Event& b) { return a.t < b.t; });
  core::EventArray out;
  out.reserve(ev.size() + n);
  std::size_t j = 0;
  for (std::size_t i = 0; i < ev.size(); ++i) {
    while (j < n && extra[j].t < ev.t[i]) out.push_back(extra[j++]);
    out.push_back(ev[i]);
  }
  while (j < n) out.push_back(extra[j++]);
  return out;
}

tp::SimSpec eventsSpec() {
  tp::SimSpec s;
  s.duration = 2.5;
  s.gt_rate = 0.0;
  s.seed = seed();
  return s;
}

tp::SimSpec gtSpec() {
  tp::SimSpec s;
  s.duration = 4.0;
  s.no_events = true;
  s.seed = seed();
  return s;
}

}  // namespace

// A 0.5 s hole in imu.csv, 2 s into a 4 s run on the gt tracks: counted up front (input_faults)
// and by the filter, which resets at the gap instead of integrating across it and starts again
// (here from the ground truth, --init groundtruth).
TEST(RunFaults, ImuGapOfHalfASecondResetsAndRecovers) {
  const auto dir = test::scratchDir();
  const fs::path ds = tp::simulateRoom(dir, gtSpec());
  ASSERT_FALSE(ds.empty());
  const Result clean = runDataset(ds, false);
  std::vector<core::ImuSample> imu = readImu(ds);
  const double t_gap = imu.front().t + 2.0, gap = 0.5;
  std::vector<core::ImuSample> cut;
  for (const core::ImuSample& m : imu)
    if (!(m.t > t_gap && m.t < t_gap + gap)) cut.push_back(m);
  io::writeImuCsv((ds / "imu.csv").string(), cut);
  const Result r = runDataset(ds, false);
  expectFinite(r.traj);
  EXPECT_EQ(r.input.imu_gaps, 1u);
  EXPECT_EQ(r.fs.imu_gaps, 1u);
  EXPECT_EQ(r.fs.resets, 1u);
  EXPECT_EQ(r.fs.divergences, 0u);
  EXPECT_EQ(r.st.imu_duplicates + r.st.imu_out_of_order + r.st.imu_non_finite, 0u);
  // No pose inside the gap: the frames there have no IMU.
  for (const core::StampedPose& p : r.traj) EXPECT_FALSE(p.t > t_gap + 0.01 && p.t < t_gap + gap);
  const double after = ate(ds, r.traj, t_gap + gap), clean_after = ate(ds, clean.traj, t_gap + gap);
  std::printf("[imu gap] seed %llu: ATE after the gap %.4f m (no gap: %.4f m), whole run %.4f m\n",
              static_cast<unsigned long long>(seed()), after, clean_after, ate(ds, r.traj));
  EXPECT_LT(after, kGapAteBound);
}

// A driver that repeats samples and delivers some late (the pipeline API; imu.csv cannot hold
// them, its reader refuses them with one line, checked at the end). Each is dropped and counted
// exactly; the filter never sees them.
TEST(RunFaults, DuplicateAndOutOfOrderImuSamplesAreDroppedAndCounted) {
  const auto dir = test::scratchDir();
  const fs::path ds = tp::simulateRoom(dir, gtSpec());
  ASSERT_FALSE(ds.empty());
  const std::vector<core::ImuSample> imu = readImu(ds);
  const Result clean = runGtWithImu(ds, imu);
  std::vector<core::ImuSample> bad;
  uint64_t dups = 0, late = 0;
  for (std::size_t i = 0; i < imu.size(); ++i) {
    bad.push_back(imu[i]);
    if (i % 100 == 50) {  // sent twice
      bad.push_back(imu[i]);
      ++dups;
    } else if (i % 100 == 75 && i + 2 < imu.size()) {  // i + 1 overtakes i + 2
      bad.push_back(imu[i + 2]);
      bad.push_back(imu[i + 1]);
      i += 2;
      ++late;
    }
  }
  const Result r = runGtWithImu(ds, bad);
  expectFinite(r.traj);
  EXPECT_EQ(r.st.imu_duplicates, dups);
  EXPECT_EQ(r.st.imu_out_of_order, late);
  EXPECT_EQ(r.st.imu_non_finite, 0u);
  EXPECT_EQ(r.st.imu_samples, imu.size() - late);  // each late sample is lost
  EXPECT_EQ(r.fs.imu_rejected, 0u);
  EXPECT_EQ(r.fs.resets, 0u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(
      r.warnings[0].find("IMU stream: " + std::to_string(dups + late) + " sample(s) dropped (" +
                         std::to_string(dups) + " repeating the previous time, " +
                         std::to_string(late) + " before it, 0 not finite)"),
      std::string::npos)
      << r.warnings[0];
  const double a = ate(ds, r.traj), a_clean = ate(ds, clean.traj);
  std::printf("[imu dup/late] seed %llu: %llu duplicates, %llu late: ATE %.4f m (clean %.4f m)\n",
              static_cast<unsigned long long>(seed()), static_cast<unsigned long long>(dups),
              static_cast<unsigned long long>(late), a, a_clean);
  EXPECT_LT(a, kImuStreamAteBound);

  // In imu.csv the same faults are one-line errors before any work, naming file and line.
  const core::RigCalibration rig = pipeline::readDatasetRig(ds.string());
  const std::string text = tp::readAll(ds / "imu.csv");
  const std::size_t l2 = text.find('\n', text.find('\n') + 1) + 1;  // start of data line 2
  const std::size_t l3 = text.find('\n', l2) + 1;
  const std::string line2 = text.substr(l2, l3 - l2);
  for (const std::string& edited :
       {text.substr(0, l3) + line2 + text.substr(l3),
        text.substr(0, l2) + text.substr(l3, text.find('\n', l3) + 1 - l3) + line2 +
            text.substr(text.find('\n', l3) + 1)}) {
    std::ofstream(ds / "imu.csv") << edited;
    try {
      pipeline::DatasetRunner(ds.string(), rig, options(rig, false));
      ADD_FAILURE() << "accepted an imu.csv with a repeated or late line";
    } catch (const io::InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      EXPECT_NE(what.find((ds / "imu.csv").string() + ":4: "), std::string::npos) << what;
      EXPECT_NE(what.find("is not after the previous sample"), std::string::npos) << what;
    }
  }
}

// A NaN rate, a NaN time and an infinite acceleration in the stream: dropped before the filter
// (which would reject the first and the last but lose its clock on the NaN time) and counted.
TEST(RunFaults, NanImuSamplesAreDroppedAndCounted) {
  const auto dir = test::scratchDir();
  const fs::path ds = tp::simulateRoom(dir, gtSpec());
  ASSERT_FALSE(ds.empty());
  std::vector<core::ImuSample> imu = readImu(ds);
  const std::size_t n = imu.size();
  imu[n / 4].w.x() = std::numeric_limits<double>::quiet_NaN();
  imu[n / 2].t = std::numeric_limits<double>::quiet_NaN();
  imu[3 * n / 4].a.z() = std::numeric_limits<double>::infinity();
  const Result r = runGtWithImu(ds, imu);
  expectFinite(r.traj);
  EXPECT_EQ(r.st.imu_non_finite, 3u);
  EXPECT_EQ(r.st.imu_duplicates + r.st.imu_out_of_order, 0u);
  EXPECT_EQ(r.st.imu_samples, n - 3);
  EXPECT_EQ(r.fs.imu_rejected, 0u);
  EXPECT_EQ(r.fs.resets, 0u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("0 before it, 3 not finite), the first at t = "), std::string::npos)
      << r.warnings[0];
  const double a = ate(ds, r.traj);
  std::printf("[imu nan] seed %llu: ATE %.4f m\n", static_cast<unsigned long long>(seed()), a);
  EXPECT_LT(a, kImuStreamAteBound);

  // In imu.csv a NaN is a one-line error naming file, line and column.
  const core::RigCalibration rig = pipeline::readDatasetRig(ds.string());
  std::string text = tp::readAll(ds / "imu.csv");
  const std::size_t l2 = text.find('\n', text.find('\n') + 1) + 1;
  const std::size_t c = text.find(',', l2);
  text.replace(c + 1, text.find(',', c + 1) - c - 1, "nan");
  std::ofstream(ds / "imu.csv") << text;
  try {
    pipeline::DatasetRunner(ds.string(), rig, options(rig, false));
    ADD_FAILURE() << "accepted a NaN in imu.csv";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_NE(what.find((ds / "imu.csv").string() + ":3: "), std::string::npos) << what;
    EXPECT_NE(what.find("wx"), std::string::npos) << what;
  }
}

namespace {

// The front-end's frame clock (kFixedRate, EventFrontend): frame k at t_first + k / rate, each
// frame interval (t_{k-1}, t_k], frames up to the last event. Per camera the events of each
// interval, counted from the files: what the per-frame cap must see.
std::array<std::vector<std::size_t>, 2> eventsPerFrame(const fs::path& ds, double rate) {
  std::array<core::EventArray, 2> ev;
  for (int i = 0; i < 2; ++i) {
    io::DsecEventReader r((ds / (i == 0 ? "events_left.h5" : "events_right.h5")).string(), 160,
                          120);
    ev[i] = r.readIndexRange(0, r.size());
  }
  const double t_first = std::min(ev[0].t.front(), ev[1].t.front());
  const double t_last = std::max(ev[0].t.back(), ev[1].t.back());
  const double period = 1.0 / rate;
  std::array<std::vector<std::size_t>, 2> n;
  std::array<std::size_t, 2> b{0, 0};
  for (long k = 1;; ++k) {
    const double tf = t_first + static_cast<double>(k) * period;
    if (tf > t_last) break;
    for (int i = 0; i < 2; ++i) {
      const std::size_t e =
          std::upper_bound(ev[i].t.begin() + b[i], ev[i].t.end(), tf) - ev[i].t.begin();
      n[i].push_back(e - b[i]);
      b[i] = e;
    }
  }
  return n;
}

fs::path copyDataset(const fs::path& ds, const std::string& name) {
  const fs::path out = ds.parent_path() / name;
  fs::remove_all(out);
  fs::copy(ds, out, fs::copy_options::recursive);
  return out;
}

double firstEventTime(const fs::path& ds) {
  io::DsecEventReader l((ds / "events_left.h5").string(), 160, 120);
  io::DsecEventReader r((ds / "events_right.h5").string(), 160, 120);
  return std::min(l.tFirst(), r.tFirst());
}

}  // namespace

// One camera covered for 1 s (no events from t0 + 0.8 to t0 + 1.8 s of a 2.5 s run). The right one
// dark: the tracker goes on with the left camera alone (mono); the left one dark: the tracker
// (it follows the left camera) has nothing, and the filter runs on the IMU alone for about a
// second, inside msckf.faults.max_featureless_time (2 s), then picks the tracks up again.
TEST(RunFaults, CameraBlackedOutForOneSecondDegradesAndRecovers) {
  const auto dir = test::scratchDir();
  const fs::path ds = tp::simulateRoom(dir, eventsSpec());
  ASSERT_FALSE(ds.empty());
  const double t0 = firstEventTime(ds),
               td = pipeline::readDatasetRig(ds.string()).timeshift_cam_imu;
  const Result clean = runDataset(ds, true);
  EXPECT_EQ(clean.st.dark_frames[0] + clean.st.dark_frames[1], 0u);
  EXPECT_TRUE(clean.warnings.empty()) << clean.warnings[0];
  const double clean_after = ate(ds, clean.traj, t0 + td + 2.0);
  for (int cam = 0; cam < 2; ++cam) {
    SCOPED_TRACE(cam == 0 ? "left dark" : "right dark");
    const fs::path d = copyDataset(ds, cam == 0 ? "left_dark" : "right_dark");
    rewriteEvents(d / (cam == 0 ? "events_left.h5" : "events_right.h5"), 160, 120,
                  [&](core::EventArray* ev) { *ev = withoutSpan(*ev, t0 + 0.8, t0 + 1.8); });
    const Result r = runDataset(d, true);
    expectFinite(r.traj);
    // 30 Hz frames: the intervals (t0 + (k - 1) / 30, t0 + k / 30] for k = 25..54 lie in the
    // dark second, one stretch of exactly 1 s; the other camera is never dark.
    EXPECT_EQ(r.st.dark_frames[cam], 30u);
    EXPECT_EQ(r.st.dark_stretches[cam], 1u);
    EXPECT_NEAR(r.st.dark_longest_s[cam], 1.0, 1e-6);
    EXPECT_EQ(r.st.dark_frames[1 - cam], 0u);
    EXPECT_EQ(r.fs.resets, 0u);
    if (cam == 1) {
      // Mono: every dark frame is tracked on the left alone.
      EXPECT_GE(r.st.frames_one_camera[0], 30u);
      EXPECT_EQ(r.fs.frames_imu_only, 0u);
    } else {
      // IMU only: the surface fades within a few eta (10 ms), so nearly all dark frames.
      EXPECT_GE(r.fs.frames_imu_only, 25u);
      EXPECT_GT(r.fs.imu_only_max_s, 0.8);
      EXPECT_LT(r.fs.imu_only_max_s, msckf::MsckfOptions{}.faults.max_featureless_time);
    }
    const std::string kind = cam == 0 ? "left camera: dark" : "right camera: dark";
    ASSERT_GE(r.warnings.size(), 1u);
    EXPECT_EQ(r.warnings[0].rfind(kind, 0), 0u) << r.warnings[0];
    const double after = ate(d, r.traj, t0 + td + 2.0);
    std::printf(
        "[%s camera dark 1 s] seed %llu: dark frames %llu, one-camera frames %llu/%llu, "
        "IMU-only frames %llu (longest %.2f s); ATE from 0.2 s after %.4f m (no fault: "
        "%.4f m), whole run %.4f m (no fault %.4f m)\n",
        cam == 0 ? "left" : "right", static_cast<unsigned long long>(seed()),
        static_cast<unsigned long long>(r.st.dark_frames[cam]),
        static_cast<unsigned long long>(r.st.frames_one_camera[0]),
        static_cast<unsigned long long>(r.st.frames_one_camera[1]),
        static_cast<unsigned long long>(r.fs.frames_imu_only), r.fs.imu_only_max_s, after,
        clean_after, ate(d, r.traj), ate(ds, clean.traj));
    EXPECT_LT(after, kBlackoutAteBound);
    if (cam == 1) continue;
    // esvio_run says it once per kind on stderr and counts it in --stats.
    const tp::ToolResult t =
        tp::runTool("esvio_run",
                    {"--dataset", d.string(), "--out", (dir / "t.tum").string(), "--init",
                     "groundtruth", "--quiet", "--stats", (dir / "s.json").string()},
                    dir);
    ASSERT_EQ(t.exit_code, 3) << t.err;  // complete with faults
    std::string expected;
    for (const std::string& w : r.warnings) expected += "esvio_run: warning: " + w + "\n";
    EXPECT_EQ(t.err, expected);
    const nlohmann::json j = nlohmann::json::parse(tp::readAll(dir / "s.json"));
    EXPECT_EQ(j.at("run_faults").at("dark_frames"), nlohmann::json({30, 0}));
    EXPECT_EQ(j.at("run_faults").at("frames_no_features").get<uint64_t>(), r.st.frames_no_features);
    EXPECT_EQ(j.at("msckf").at("frames_imu_only").get<uint64_t>(), r.fs.frames_imu_only);
  }
}

// A 10x burst (0.2 s in which each camera gets nine random events for each of its own) and
// 300 k random events within 10 ms in both cameras: the intervals over the cap (10 events per
// pixel, 192 000 at 160 x 120) are subsampled to it, counted to the event, and the result does
// not depend on how the events were read (the cap sees whole frame intervals). The 300 k always
// exceed the cap; the 10x burst only where the scene was busy already (seed 1: 6 of its frames,
// seed 2: none, its frames stay under 192 000: a rate limit, not a noise filter).
TEST(RunFaults, EventBurstsAreCappedPerFrameAndCountedExactly) {
  const auto dir = test::scratchDir();
  const fs::path ds = tp::simulateRoom(dir, eventsSpec());
  ASSERT_FALSE(ds.empty());
  const double t0 = firstEventTime(ds),
               td = pipeline::readDatasetRig(ds.string()).timeshift_cam_imu;
  const fs::path d = copyDataset(ds, "burst");
  for (int i = 0; i < 2; ++i)
    rewriteEvents(d / (i == 0 ? "events_left.h5" : "events_right.h5"), 160, 120,
                  [&](core::EventArray* ev) {
                    const double b0 = t0 + 0.8, b1 = t0 + 1.0;
                    std::size_t in = 0;
                    for (double t : ev->t) in += t >= b0 && t < b1;
                    *ev = withNoise(*ev, b0, b1, 9 * in, 160, 120, 10 + i);
                    *ev = withNoise(*ev, t0 + 1.3, t0 + 1.31, 300000, 160, 120, 20 + i);
                  });
  const Result r = runDataset(d, true);
  expectFinite(r.traj);
  const std::array<std::vector<std::size_t>, 2> n = eventsPerFrame(d, 30.0);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(r.st.event_cap[i], 192000u);  // 10 events per pixel
    uint64_t capped = 0, dropped = 0, most = 0;
    for (std::size_t v : n[i]) {
      most = std::max<uint64_t>(most, v);
      if (v > r.st.event_cap[i]) {
        ++capped;
        dropped += v - r.st.event_cap[i];
      }
    }
    EXPECT_GE(capped, 1u);  // the 300 k
    EXPECT_EQ(r.st.frames_capped[i], capped);
    EXPECT_EQ(r.st.events_dropped[i], dropped);
    EXPECT_EQ(r.st.events_max_per_frame[i], most);
    std::printf("[burst] cam %d: %llu frames capped, %llu events dropped, most %llu in a frame\n",
                i, static_cast<unsigned long long>(capped),
                static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(most));
  }
  EXPECT_EQ(r.fs.resets, 0u);
  const double after = ate(d, r.traj, t0 + td + 1.5);
  std::printf("[burst] seed %llu: ATE from 0.2 s after the last burst %.4f m, whole run %.4f m\n",
              static_cast<unsigned long long>(seed()), after, ate(d, r.traj));
  EXPECT_LT(after, kBurstAteBound);

  // Deterministic and independent of the read window (over the first 1.5 s, through both
  // bursts: a shorter second run).
  const core::RigCalibration rig = pipeline::readDatasetRig(d.string());
  pipeline::RunnerOptions ro;
  ro.event_window = 0.0037;
  ro.max_duration = 1.5;
  const pipeline::PipelineOptions opt = options(rig, true);
  pipeline::DatasetRunner runner(d.string(), rig, opt, ro);
  pipeline::Odometry odo(rig, opt);
  runner.run(odo);
  const core::Trajectory& w = odo.trajectory();
  std::size_t compared = 0;
  for (std::size_t k = 0; k < w.size() && k < r.traj.size() && w[k].t < t0 + td + 1.4; ++k) {
    EXPECT_EQ(w[k].t, r.traj[k].t);
    EXPECT_EQ(w[k].T.p, r.traj[k].T.p);
    ++compared;
  }
  EXPECT_GE(compared, 35u);
  EXPECT_EQ(odo.stats().events_dropped[0], r.st.events_dropped[0]);
  EXPECT_EQ(odo.stats().frames_capped[1], r.st.frames_capped[1]);
}

// No feature at all for 2.5 s (both cameras blind, the frames keep coming): the filter runs on
// the IMU alone for msckf.faults.max_featureless_time (2 s), then resets once and starts again
// (from the ground truth here); the last 0.5 s of blindness stay under the bound.
TEST(RunFaults, BlindLongerThanTheFeaturelessBoundResetsOnce) {
  const auto dir = test::scratchDir();
  const fs::path ds = tp::simulateRoom(dir, gtSpec());
  ASSERT_FALSE(ds.empty());
  const std::vector<core::ImuSample> imu = readImu(ds);
  const double b0 = imu.front().t + 1.0, b1 = b0 + 2.5;
  const Result r = runGtWithImu(ds, imu, [&](double t) { return t >= b0 && t < b1; });
  expectFinite(r.traj);
  EXPECT_EQ(r.fs.featureless, 1u);
  EXPECT_EQ(r.fs.resets, 1u);
  EXPECT_EQ(r.fs.imu_gaps + r.fs.divergences, 0u);
  EXPECT_NE(r.fs.last_fault.find("no features for 2.0"), std::string::npos) << r.fs.last_fault;
  EXPECT_GT(r.fs.imu_only_max_s, 2.0);
  EXPECT_LT(r.fs.imu_only_max_s, 2.0 + 0.04);  // within a frame (30 Hz) of the bound
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("1 reset(s) for it"), std::string::npos) << r.warnings[0];
  const double after = ate(ds, r.traj, b1 + 0.1);
  std::printf("[blind 2.5 s] seed %llu: %s; IMU-only frames %llu; ATE after %.4f m\n",
              static_cast<unsigned long long>(seed()), r.fs.last_fault.c_str(),
              static_cast<unsigned long long>(r.fs.frames_imu_only), after);
  EXPECT_LT(after, kGapAteBound);
}
