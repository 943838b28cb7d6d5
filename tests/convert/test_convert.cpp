// esvio_convert on the real samples of ../shared/data/events and on bad inputs. The expected
// counts and first / last stamps are ../shared/data/README.md's and tests/io/reference_decode.py's
// (an independent decoder), not the converter's output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "estimator/io/aedat4.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/prophesee_raw.h"
#include "estimator/io/trajectory_io.h"
#include "estimator/pipeline/dataset_runner.h"
#include "tests/test_util.h"

namespace esvio {
namespace {

namespace fs = std::filesystem;

struct ToolResult {
  int exit_code = -1;
  std::string out, err;
};

std::string readAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

ToolResult convert(const std::vector<std::string>& args, const fs::path& dir) {
  std::string cmd = quote((fs::path(ESVIO_TOOLS_DIR) / "esvio_convert").string());
  for (const auto& a : args) cmd.append(" ").append(quote(a));
  const fs::path o = dir / "convert.stdout", e = dir / "convert.stderr";
  cmd.append(" > ").append(quote(o.string())).append(" 2> ").append(quote(e.string()));
  const int status = std::system(cmd.c_str());
  ToolResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readAll(o);
  r.err = readAll(e);
  return r;
}

fs::path events(const std::string& name) { return test::sharedData() / "events" / name; }

// A stationary IMU at 1 kHz over [t0, t1] (seconds, the sensor's clock): the Prophesee samples
// have no IMU, and the dataset contract needs one.
std::string writeImu(const fs::path& dir, double t0, double t1) {
  std::vector<core::ImuSample> s;
  for (int k = 0; t0 + k * 1e-3 <= t1 + 1e-12; ++k) {
    core::ImuSample m;
    m.t = t0 + k * 1e-3;
    m.a = core::Vec3(0, 0, 9.81);
    s.push_back(m);
  }
  const std::string path = (dir / "imu.csv").string();
  io::writeImuCsv(path, s);
  return path;
}

// A Kalibr camchain of a w x h pinhole stereo pair (no such file ships for these sensors).
std::string writeCalib(const fs::path& dir, int w, int h) {
  auto cam = [&](const char* name, double tx) {
    std::ostringstream s;
    s << name << ":\n  camera_model: pinhole\n  intrinsics: [" << 0.8 * w << ", " << 0.8 * w << ", "
      << w / 2.0 << ", " << h / 2.0 << "]\n  distortion_model: radtan\n"
      << "  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]\n  resolution: [" << w << ", " << h << "]\n"
      << "  T_cam_imu:\n  - [1.0, 0.0, 0.0, " << tx << "]\n  - [0.0, 1.0, 0.0, 0.0]\n"
      << "  - [0.0, 0.0, 1.0, 0.0]\n  - [0.0, 0.0, 0.0, 1.0]\n  timeshift_cam_imu: 0.0\n";
    return s.str();
  };
  const std::string imu =
      "imu:\n  accelerometer_noise_density: 0.002\n  accelerometer_random_walk: 0.0003\n"
      "  gyroscope_noise_density: 0.00016\n  gyroscope_random_walk: 2.2e-05\n"
      "  update_rate: 1000.0\n";
  return test::writeFile(dir, "calib.yaml", cam("cam0", 0.0) + cam("cam1", -0.1) + imu);
}

struct CameraCheck {
  std::size_t events, off, on;
  int64_t first_us, last_us;  // source stamps
  int first_x, first_y, first_p;
};

// Reads a converted events file back with the estimator's DSEC reader and checks it against the
// independent figures, shifted by origin_us.
void checkEvents(const std::string& path, int w, int h, const CameraCheck& c, int64_t origin_us) {
  io::DsecEventReader r(path, w, h);
  ASSERT_EQ(r.size(), c.events);
  EXPECT_EQ(r.tFirst(), static_cast<double>(c.first_us - origin_us) / 1e6);
  EXPECT_EQ(r.tLast(), static_cast<double>(c.last_us - origin_us) / 1e6);
  core::EventArray b;
  std::size_t on = 0, off = 0;
  bool first = true;
  while (r.next(b, 1 << 16)) {
    if (first) {
      EXPECT_EQ(b.x[0], c.first_x);
      EXPECT_EQ(b.y[0], c.first_y);
      EXPECT_EQ(b.p[0], c.first_p);
      first = false;
    }
    for (const int8_t p : b.p) (p > 0 ? on : off)++;
  }
  EXPECT_EQ(off, c.off);
  EXPECT_EQ(on, c.on);
}

// What esvio_run does first with --dataset: read the rig and open every stream, checking the
// clocks (DatasetRunner's constructor).
void checkOpensInEstimator(const fs::path& ds, std::size_t imu_samples) {
  const core::RigCalibration rig = pipeline::readDatasetRig(ds.string());
  pipeline::PipelineOptions po;
  pipeline::DatasetRunner runner(ds.string(), rig, po);
  EXPECT_EQ(runner.inputFaults().imu_samples, imu_samples);
}

const CameraCheck kEvt2{539481, 171626, 367855, 1317888, 1367888, 237, 121, +1};
const CameraCheck kEvt3{219596, 104064, 115532, 11718656, 11727457, 874, 200, -1};
const CameraCheck kAedat{111954, 56931, 55023, 1605537493718345, 1605537494308262, 154, 204, -1};

TEST(EsvioConvert, Evt2AsBothCamerasWithImuCsv) {
  if (!test::haveSharedData()) GTEST_SKIP() << "../shared/data absent";
  const fs::path dir = test::scratchDir();
  const std::string raw = events("prophesee_gen3_evt2_sample.raw").string();
  const std::string imu = writeImu(dir, 1.3, 1.38);
  const std::string calib =
      (test::sharedData() / "calib" / "dsec_zurich_city_04_a_left.yaml").string();
  const fs::path ds = dir / "ds";
  const ToolResult r = convert({"--left", raw, "--right", raw, "--imu", imu, "--calib", calib,
                                "--out", ds.string(), "--quiet"},
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir / "ds.partial"));
  // The origin is the IMU's first stamp, 1.3 s: the earliest of all streams.
  const auto meta = io::readMetaYaml((ds / "meta.yaml").string());
  EXPECT_EQ(meta.at("clock.origin_us"), "1300000");
  EXPECT_EQ(meta.at("events_left.events"), "539481");
  EXPECT_EQ(meta.at("events_right.source_first_s"), "1.317888");
  EXPECT_EQ(meta.at("events_right.first_s"), "0.017888");
  EXPECT_EQ(meta.at("events_left.last_s"), "0.067888");
  EXPECT_EQ(meta.at("imu.samples"), "81");
  EXPECT_EQ(meta.at("imu.first_s"), "0.0");
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(ds.string());
  checkEvents(p.events_left, 640, 480, kEvt2, 1300000);
  checkEvents(p.events_right, 640, 480, kEvt2, 1300000);
  checkOpensInEstimator(ds, 81);
}

TEST(EsvioConvert, Evt3WithExplicitTimeOriginAndGroundTruth) {
  if (!test::haveSharedData()) GTEST_SKIP() << "../shared/data absent";
  const fs::path dir = test::scratchDir();
  const std::string raw = events("prophesee_gen41_evt3_sample.raw").string();
  const std::string imu = writeImu(dir, 11.71, 11.73);
  const std::string calib = writeCalib(dir, 1280, 720);
  core::Trajectory gt;
  for (int k = 0; k < 5; ++k) gt.push_back({11.71 + 0.005 * k, core::Pose()});
  const std::string gt_path = (dir / "gt.tum").string();
  io::writeTumTrajectory(gt_path, gt);
  const fs::path ds = dir / "ds";
  const ToolResult r =
      convert({"--left", raw, "--right", raw, "--imu", imu, "--groundtruth", gt_path, "--calib",
               calib, "--out", ds.string(), "--time-origin", "11.7", "--quiet"},
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto meta = io::readMetaYaml((ds / "meta.yaml").string());
  EXPECT_EQ(meta.at("clock.origin_us"), "11700000");
  EXPECT_EQ(meta.at("events_left.format"), "EVT 3.0");
  EXPECT_EQ(meta.at("groundtruth.poses"), "5");
  EXPECT_EQ(meta.at("groundtruth.format"), "tum");
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(ds.string());
  checkEvents(p.events_left, 1280, 720, kEvt3, 11700000);
  checkEvents(p.events_right, 1280, 720, kEvt3, 11700000);
  const core::Trajectory back = io::readTrajectory(p.groundtruth);
  ASSERT_EQ(back.size(), 5u);
  EXPECT_NEAR(back.front().t, 0.01, 1e-12);
  EXPECT_NEAR(back.back().t, 0.03, 1e-12);
  checkOpensInEstimator(ds, 21);
}

TEST(EsvioConvert, Aedat4EventsAndImuFromOneFile) {
  if (!test::haveSharedData()) GTEST_SKIP() << "../shared/data absent";
  const fs::path dir = test::scratchDir();
  const std::string aedat = events("dvxplorer_sample.aedat4").string();
  const std::string calib = writeCalib(dir, 320, 240);
  const fs::path ds = dir / "ds";
  const ToolResult r = convert({"--left", aedat, "--right", aedat, "--imu", aedat, "--calib", calib,
                                "--out", ds.string(), "--quiet"},
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The first event (…493 718 345 us) comes before the first IMU sample (…493 718 788 us).
  const int64_t origin = 1605537493718345;
  const auto meta = io::readMetaYaml((ds / "meta.yaml").string());
  EXPECT_EQ(meta.at("clock.origin_us"), std::to_string(origin));
  EXPECT_EQ(meta.at("events_left.last_s"), "0.589917");
  EXPECT_EQ(meta.at("imu.samples"), "475");
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(ds.string());
  checkEvents(p.events_left, 320, 240, kAedat, origin);
  checkEvents(p.events_right, 320, 240, kAedat, origin);
  // IMU: count, span and the first sample's values, from the reference decoder (g, deg/s).
  io::ImuCsvReader imu(p.imu);
  std::vector<core::ImuSample> all;
  core::ImuSample s;
  while (imu.next(&s)) all.push_back(s);
  ASSERT_EQ(all.size(), 475u);
  EXPECT_EQ(all.front().t, (1605537493718788 - origin) / 1e6);
  EXPECT_EQ(all.back().t, (1605537494307448 - origin) / 1e6);
  EXPECT_NEAR(all.front().a.x(), 0.1263427734375 * 9.81, 1e-6);
  EXPECT_NEAR(all.front().a.y(), -0.9951171875 * 9.81, 1e-6);
  EXPECT_NEAR(all.front().w.x(), 0.4119872748851776 * M_PI / 180, 1e-9);
  checkOpensInEstimator(ds, 475);
}

TEST(EsvioConvert, MaxEventsPrefixMatchesTheReader) {
  if (!test::haveSharedData()) GTEST_SKIP() << "../shared/data absent";
  const fs::path dir = test::scratchDir();
  const std::string aedat = events("dvxplorer_sample.aedat4").string();
  const std::string calib = writeCalib(dir, 320, 240);
  const fs::path ds = dir / "ds";
  const ToolResult r =
      convert({"--left", aedat, "--right", aedat, "--imu", aedat, "--calib", calib, "--out",
               ds.string(), "--max-events", "50000", "--batch", "7000", "--quiet"},
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  io::Aedat4EventReader ref(aedat);
  core::EventArray want;
  ASSERT_EQ(ref.next(50000, &want), 50000u);
  io::DsecEventReader got(io::DatasetPaths::fromDirectory(ds.string()).events_left, 320, 240);
  core::EventArray b;
  ASSERT_TRUE(got.next(b, 100000));
  ASSERT_EQ(b.size(), 50000u);
  const int64_t origin = 1605537493718345;
  for (std::size_t k = 0; k < b.size(); k += 997) {
    EXPECT_EQ(b.t[k], (std::llround(want.t[k] * 1e6) - origin) / 1e6) << k;
    EXPECT_EQ(b.x[k], want.x[k]);
    EXPECT_EQ(b.y[k], want.y[k]);
    EXPECT_EQ(b.p[k], want.p[k]);
  }
  EXPECT_EQ(b.t.back(), (std::llround(want.t.back() * 1e6) - origin) / 1e6);
  const auto meta = io::readMetaYaml((ds / "meta.yaml").string());
  EXPECT_EQ(meta.at("events_left.truncated_by_max_events"), "true");
}

// A dataset's own DSEC h5 files convert too (the format the estimator reads): every event comes
// back, shifted by the new origin.
TEST(EsvioConvert, DsecH5InputRoundTrips) {
  const fs::path dir = test::scratchDir();
  const std::string calib = writeCalib(dir, 320, 240);
  core::EventArray ev;
  for (int k = 0; k < 5000; ++k)
    ev.push_back({2.0 + 1e-4 * k, static_cast<uint16_t>(k % 320), static_cast<uint16_t>(k % 240),
                  static_cast<int8_t>(k % 3 == 0 ? 1 : -1)});
  const std::string h5 = (dir / "in.h5").string();
  {
    io::DsecEventWriter::Options wo;
    wo.width = 320;
    wo.height = 240;
    io::DsecEventWriter w(h5, wo);
    w.append(ev);
    w.close();
  }
  const std::string imu = writeImu(dir, 1.9, 2.6);
  const fs::path ds = dir / "ds";
  const ToolResult r = convert({"--left", h5, "--right", h5, "--imu", imu, "--calib", calib,
                                "--out", ds.string(), "--batch", "1000", "--quiet"},
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  io::DsecEventReader back(io::DatasetPaths::fromDirectory(ds.string()).events_left, 320, 240);
  core::EventArray got;
  ASSERT_TRUE(back.next(got, 10000));
  ASSERT_EQ(got.size(), ev.size());
  for (std::size_t k = 0; k < ev.size(); ++k) {
    ASSERT_EQ(got.t[k], (std::llround(ev.t[k] * 1e6) - 1900000) / 1e6) << k;
    ASSERT_EQ(got.x[k], ev.x[k]);
    ASSERT_EQ(got.y[k], ev.y[k]);
    ASSERT_EQ(got.p[k], ev.p[k]);
  }
  const auto meta = io::readMetaYaml((ds / "meta.yaml").string());
  EXPECT_EQ(meta.at("events_left.format"), "DSEC h5");
  checkOpensInEstimator(ds, 701);
}

// Same inputs, same bytes: every output file of two conversions is identical.
TEST(EsvioConvert, SameInputsGiveIdenticalFiles) {
  const fs::path dir = test::scratchDir();
  const std::string calib = writeCalib(dir, 320, 240);
  std::string text = "320 240\n";
  for (int k = 0; k < 3000; ++k)
    text += std::to_string(0.5 + 1e-4 * k) + " " + std::to_string(k % 320) + " " +
            std::to_string((7 * k) % 240) + " " + std::to_string(k % 2) + "\n";
  const std::string txt = test::writeFile(dir, "ev.txt", text);
  const std::string imu = writeImu(dir, 0.45, 0.9);
  for (const char* out : {"a", "b"}) {
    const ToolResult r = convert({"--left", txt, "--right", txt, "--imu", imu, "--calib", calib,
                                  "--out", (dir / out).string(), "--quiet"},
                                 dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (const char* f : {"events_left.h5", "events_right.h5", "imu.csv", "calib.yaml", "meta.yaml"})
    EXPECT_EQ(readAll(dir / "a" / f), readAll(dir / "b" / f)) << f;
  EXPECT_EQ(io::readMetaYaml((dir / "a" / "meta.yaml").string()).at("events_left.events"), "3000");
}

// A ROS1 bag written by python3-rosbag (tests/io/write_test_bag.py; its docstring defines every
// stamp and pixel): stereo events, IMU and ground truth from one file, read back through the
// dataset contract.
TEST(EsvioConvert, RosbagStereoImuAndGroundTruthFromOneBag) {
  if (std::system("/usr/bin/python3 -c 'import rosbag, genpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "python3-rosbag not installed (tools/install_deps.sh)";
  const fs::path dir = test::scratchDir();
  const std::string bag = (dir / "rec.bag").string();
  ASSERT_EQ(std::system(("/usr/bin/python3 " +
                         quote((test::sourceDir() / "tests/io/write_test_bag.py").string()) + " " +
                         quote(bag) + " --compression lz4")
                            .c_str()),
            0);
  const std::string calib = writeCalib(dir, 346, 260);
  const fs::path ds = dir / "ds";
  // Without topics: refused, with the bag's topics of the type asked for.
  ToolResult r = convert({"--bag", bag, "--calib", calib, "--out", ds.string(), "--quiet"}, dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err,
            "esvio_convert: error: " + bag +
                ": a ROS bag: name its event topic with --left-topic (it has /davis/left/events "
                "(dvs_msgs/EventArray), /davis/right/events (dvs_msgs/EventArray), "
                "/prophesee/events (prophesee_event_msgs/EventArray))\n");
  EXPECT_FALSE(fs::exists(ds));
  r = convert({"--bag", bag, "--left-topic", "/davis/left/events", "--right-topic",
               "/davis/right/events", "--imu-topic", "/davis/left/imu", "--groundtruth-topic",
               "/gt/pose", "--calib", calib, "--out", ds.string(), "--quiet"},
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Origin: the earliest stamp, the left camera's and the IMU's first (T0 floored to the us).
  const int64_t t0_us = 1500000000123456LL;
  const auto meta = io::readMetaYaml((ds / "meta.yaml").string());
  EXPECT_EQ(meta.at("clock.origin_us"), std::to_string(t0_us));
  EXPECT_EQ(meta.at("events_left.events"), "10000");
  EXPECT_EQ(meta.at("events_right.events"), "10000");
  EXPECT_EQ(meta.at("events_left.format"), "ROS bag dvs_msgs/EventArray");
  EXPECT_EQ(meta.at("events_right.topic"), "/davis/right/events");
  EXPECT_EQ(meta.at("imu.samples"), "200");
  EXPECT_EQ(meta.at("imu.topic"), "/davis/left/imu");
  EXPECT_EQ(meta.at("groundtruth.poses"), "20");
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(ds.string());
  // Event k of camera c at T0 + 10 us k + 3 us c (T0's 789 ns truncated): stored (us - origin).
  for (int c = 0; c < 2; ++c) {
    io::DsecEventReader er(c == 0 ? p.events_left : p.events_right, 346, 260);
    ASSERT_EQ(er.size(), 10000u);
    EXPECT_EQ(er.tFirst(), static_cast<double>(3 * c) / 1e6);
    EXPECT_EQ(er.tLast(), static_cast<double>(10 * 9999 + 3 * c) / 1e6);
    core::EventArray b;
    ASSERT_TRUE(er.next(b, 20000));
    EXPECT_EQ(b.x[4321], (7 * 4321 + c) % 346);
    EXPECT_EQ(b.y[4321], (3 * 4321) % 260);
    EXPECT_EQ(b.p[4320], 1);
    EXPECT_EQ(b.p[4321], -1);
  }
  std::vector<core::ImuSample> imu;
  io::ImuCsvReader ir(p.imu);
  for (core::ImuSample m; ir.next(&m);) imu.push_back(m);
  ASSERT_EQ(imu.size(), 200u);
  EXPECT_EQ(imu[137].t, 0.137);
  EXPECT_EQ(imu[137].w.x(), 0.137);
  EXPECT_EQ(imu[137].a.z(), 9.81 + 0.137);
  const core::Trajectory gt = io::readTrajectory(p.groundtruth);
  ASSERT_EQ(gt.size(), 20u);
  EXPECT_NEAR(gt[7].t, 0.070000789, 1e-6);  // poses keep their nanoseconds
  EXPECT_NEAR(gt[7].T.p.x(), 0.7, 1e-9);
  checkOpensInEstimator(ds, 200);
}

// VECtor as it is distributed: <seq>.synced.{left,right}_event.hdf5 in the DSEC layout (here
// written by h5py, tests/io/write_dsec_h5.py: the left file as VECtor's readers index it, the
// right one as DSEC ships its files), the IMU from the sequence's bag (write_test_bag.py, the
// same clock) and gt.txt in TUM with Unix stamps. The calibration is VECtor's own ROS
// camera_info pair when ../shared/data is present.
TEST(EsvioConvert, VectorHdf5PairWithImuFromItsBagAndTumGroundTruth) {
  if (std::system("/usr/bin/python3 -c 'import h5py, rosbag, genpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "python3-h5py or python3-rosbag not installed (tools/install_deps.sh)";
  const fs::path dir = test::scratchDir();
  const std::string py = "/usr/bin/python3 " + quote(test::sourceDir().string() + "/tests/io/");
  const std::string left = (dir / "seq.synced.left_event.hdf5").string();
  const std::string right = (dir / "seq.synced.right_event.hdf5").string();
  ASSERT_EQ(std::system((py + "write_dsec_h5.py " + quote(left) +
                         " --camera 0 --compression gzip --t-dtype int64 --offset-shape array")
                            .c_str()),
            0);
  ASSERT_EQ(std::system((py + "write_dsec_h5.py " + quote(right) +
                         " --camera 1 --compression blosc --t-dtype uint32 --offset-shape scalar")
                            .c_str()),
            0);
  const std::string bag = (dir / "seq.synced.imu.bag").string();
  ASSERT_EQ(std::system((py + "write_test_bag.py " + quote(bag)).c_str()), 0);
  // gt.txt: 20 poses at 100 Hz from T0 (Unix seconds, as VECtor's gt.txt).
  std::string gt_text;
  for (int i = 0; i < 20; ++i)
    gt_text += "1500000000." + std::to_string(123456 + 10000 * i) + " " + std::to_string(0.1 * i) +
               " 0.2 0.3 0 0 0 1\n";
  const std::string gt = test::writeFile(dir, "seq.synced.gt.txt", gt_text);
  const bool real_calib = fs::exists(test::sharedData() / "calib" / "vector_left.yaml");
  const std::string calib = real_calib
                                ? (test::sharedData() / "calib" / "vector_left.yaml").string()
                                : writeCalib(dir, 640, 480);
  const fs::path ds = dir / "ds";
  const ToolResult r =
      convert({"--left", left, "--right", right, "--imu", bag, "--imu-topic", "/davis/left/imu",
               "--groundtruth", gt, "--calib", calib, "--out", ds.string(), "--quiet"},
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Origin: the earliest stamp, T0 (the left camera's first event and the IMU's first sample).
  const int64_t t0_us = 1500000000123456LL;
  const auto meta = io::readMetaYaml((ds / "meta.yaml").string());
  EXPECT_EQ(meta.at("clock.origin_us"), std::to_string(t0_us));
  EXPECT_EQ(meta.at("events_left.events"), "20000");
  EXPECT_EQ(meta.at("events_right.events"), "20000");
  EXPECT_EQ(meta.at("events_left.format"), "DSEC h5");
  EXPECT_EQ(meta.at("imu.samples"), "200");
  EXPECT_EQ(meta.at("groundtruth.poses"), "20");
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(ds.string());
  // Event k of camera c at T0 + 10 us k + 3 us c: stored as (us - origin).
  for (int c = 0; c < 2; ++c) {
    io::DsecEventReader er(c == 0 ? p.events_left : p.events_right, 640, 480);
    ASSERT_EQ(er.size(), 20000u);
    EXPECT_EQ(er.tFirst(), static_cast<double>(3 * c) / 1e6);
    EXPECT_EQ(er.tLast(), static_cast<double>(10 * 19999 + 3 * c) / 1e6);
    core::EventArray b;
    ASSERT_TRUE(er.next(b, 40000));
    ASSERT_EQ(b.size(), 20000u);
    EXPECT_EQ(b.t[12345], static_cast<double>(10 * 12345 + 3 * c) / 1e6);
    EXPECT_EQ(b.x[12345], (7 * 12345 + c) % 640);
    EXPECT_EQ(b.y[12345], (3 * 12345) % 480);
    EXPECT_EQ(b.p[12345], 1);  // 12345 % 3 == 0
    EXPECT_EQ(b.p[12346], -1);
  }
  const core::Trajectory traj = io::readTrajectory(p.groundtruth);
  ASSERT_EQ(traj.size(), 20u);
  EXPECT_NEAR(traj[7].t, 0.07, 1e-6);
  EXPECT_NEAR(traj[7].T.p.x(), 0.7, 1e-9);
  checkOpensInEstimator(ds, 200);
}

TEST(EsvioConvert, BadInputsGiveOneLineAndWriteNothing) {
  const fs::path dir = test::scratchDir();
  const std::string calib = writeCalib(dir, 320, 240);
  const std::string txt = test::writeFile(dir, "ev.txt", "320 240\n0.1 1 2 1\n0.2 3 4 0\n");
  const std::string imu = writeImu(dir, 0.0, 0.3);
  const fs::path ds = dir / "ds";
  // Exit 1 and exactly one error line, the last one on stderr (calibration warnings may come
  // before it).
  auto oneLineError = [](const ToolResult& r, const std::string& needle) {
    EXPECT_EQ(r.exit_code, 1) << r.err;
    const std::size_t at = r.err.find("esvio_convert: error: ");
    ASSERT_NE(at, std::string::npos) << r.err;
    const std::string line = r.err.substr(at);
    EXPECT_NE(line.find(needle), std::string::npos) << r.err;
    EXPECT_EQ(std::count(line.begin(), line.end(), '\n'), 1) << r.err;
    EXPECT_EQ(line.back(), '\n');
  };
  // A missing event file.
  const std::string missing = (dir / "nope.raw").string();
  oneLineError(convert({"--left", missing, "--right", txt, "--imu", imu, "--calib", calib, "--out",
                        ds.string()},
                       dir),
               "esvio_convert: error: " + missing + ": no such file");
  // An unknown format.
  const std::string junk = test::writeFile(dir, "junk.bin", "not events at all\n");
  oneLineError(convert({"--left", txt, "--right", junk, "--imu", imu, "--calib", calib, "--out",
                        ds.string()},
                       dir),
               junk + ":byte 0: unknown event file format");
  // A missing calibration.
  oneLineError(convert({"--left", txt, "--right", txt, "--imu", imu, "--calib",
                        (dir / "nocalib.yaml").string(), "--out", ds.string()},
                       dir),
               "nocalib.yaml");
  // An event file given as IMU.
  const std::string raw_like = test::writeFile(dir, "x.raw", "% evt 2.0\n");
  oneLineError(convert({"--left", txt, "--right", txt, "--imu", raw_like, "--calib", calib, "--out",
                        ds.string()},
                       dir),
               raw_like + ":byte 0: not an IMU file");
  // An event outside the calibration's sensor. In a text file the reader names the line...
  const std::string wide = test::writeFile(dir, "wide.txt", "0.1 1 2 1\n0.15 5 6 1\n0.2 400 4 0\n");
  oneLineError(convert({"--left", txt, "--right", wide, "--imu", imu, "--calib", calib, "--out",
                        ds.string()},
                       dir),
               "wide.txt:3: pixel (400, 4) outside the 320x240 sensor");
  // ... in a file whose own sensor is larger (the 640x480 EVT 2.0 sample against a 320x240
  // calibration) the converter names the file and the event's index: the first event of the
  // sample outside 320x240 is found by the reader below, not by the converter.
  if (test::haveSharedData()) {
    const std::string raw = events("prophesee_gen3_evt2_sample.raw").string();
    io::PropheseeRawReader ref(raw);
    core::EventArray b;
    std::size_t index = 0, seen = 0;
    bool found = false;
    while (!found && ref.next(1 << 16, &b) > 0) {
      for (std::size_t k = 0; k < b.size() && !found; ++k)
        if (b.x[k] >= 320 || b.y[k] >= 240) {
          index = seen + k;
          found = true;
          const std::string want = raw + ":event " + std::to_string(index) + ": pixel (" +
                                   std::to_string(b.x[k]) + ", " + std::to_string(b.y[k]) +
                                   ") is outside the calibration's 320x240 sensor";
          oneLineError(convert({"--left", txt, "--right", raw, "--imu", imu, "--calib", calib,
                                "--out", ds.string()},
                               dir),
                       want);
        }
      seen += b.size();
    }
    EXPECT_TRUE(found);
  }
  EXPECT_FALSE(fs::exists(ds));
  EXPECT_FALSE(fs::exists(dir / "ds.partial"));
  // An existing --out is refused and left as it was; --overwrite replaces it.
  fs::create_directories(ds);
  test::writeFile(ds, "mine.txt", "keep me");
  oneLineError(
      convert({"--left", txt, "--right", txt, "--imu", imu, "--calib", calib, "--out", ds.string()},
              dir),
      "already exists (pass --overwrite to replace it)");
  EXPECT_TRUE(fs::exists(ds / "mine.txt"));
  const ToolResult ok = convert({"--left", txt, "--right", txt, "--imu", imu, "--calib", calib,
                                 "--out", ds.string(), "--overwrite", "--quiet"},
                                dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_FALSE(fs::exists(ds / "mine.txt"));
  io::DsecEventReader back(io::DatasetPaths::fromDirectory(ds.string()).events_right, 320, 240);
  EXPECT_EQ(back.size(), 2u);
  EXPECT_EQ(back.tFirst(), 0.1);  // origin 0: the IMU starts at 0 s
  // A bad option value.
  oneLineError(convert({"--left", txt, "--right", txt, "--calib", calib, "--out",
                        (dir / "ds2").string(), "--compression", "lzma"},
                       dir),
               "--compression: expected none, gzip or blosc");
}

}  // namespace
}  // namespace esvio
