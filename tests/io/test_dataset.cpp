// The dataset directory contract: paths, completeness check, meta.yaml, and a small dataset
// written with the writers and read back through DatasetPaths.
#include "estimator/io/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "estimator/io/calibration_io.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/trajectory_io.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

namespace fs = std::filesystem;
using test::scratchDir;
using test::writeFile;

TEST(Dataset, PathsFollowTheContract) {
  const auto p = DatasetPaths::fromDirectory("/data/run1");
  EXPECT_EQ(p.dir, "/data/run1");
  EXPECT_EQ(p.calib, "/data/run1/calib.yaml");
  EXPECT_EQ(p.events_left, "/data/run1/events_left.h5");
  EXPECT_EQ(p.events_right, "/data/run1/events_right.h5");
  EXPECT_EQ(p.labels_left, "/data/run1/labels_left.h5");
  EXPECT_EQ(p.labels_right, "/data/run1/labels_right.h5");
  EXPECT_EQ(p.imu, "/data/run1/imu.csv");
  EXPECT_EQ(p.groundtruth, "/data/run1/groundtruth.txt");
  EXPECT_EQ(p.meta, "/data/run1/meta.yaml");
}

TEST(Dataset, CheckCompleteNamesTheFirstMissingFile) {
  const auto dir = scratchDir();
  const auto p = DatasetPaths::fromDirectory(dir.string());
  try {
    p.checkComplete();
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + ": missing calib.yaml");
  }
  for (const auto* f : {&p.calib, &p.events_left, &p.events_right, &p.imu})
    std::ofstream(*f) << "x\n";
  EXPECT_NO_THROW(p.checkComplete(/*require_groundtruth=*/false));
  try {
    p.checkComplete(true);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + ": missing groundtruth.txt");
  }
  const auto none = DatasetPaths::fromDirectory((dir / "nope").string());
  EXPECT_THROW(none.checkComplete(), InputError);
}

TEST(Dataset, MetaYamlRoundTrip) {
  const auto dir = scratchDir();
  const std::string path = (dir / "meta.yaml").string();
  MetaMap meta;
  meta["scene"] = std::string("boxes \"v2\"\nwith: colon");
  meta["seed"] = int64_t{42};
  meta["trajectory.source"] = std::string("rpg_stereo_bin.tum");
  meta["trajectory.duration"] = 16.995148;
  meta["noise.imu.gyroscope_noise_density"] = 1.6968e-4;
  meta["noise.events.contrast_threshold"] = std::vector<double>{0.2, 0.25};
  meta["noise.events.enabled"] = true;
  meta["rate"] = 1000.0;
  writeMetaYaml(path, meta);
  const auto back = readMetaYaml(path);
  EXPECT_EQ(back.at("scene"), "boxes \"v2\"\nwith: colon");
  EXPECT_EQ(back.at("seed"), "42");
  EXPECT_EQ(back.at("trajectory.source"), "rpg_stereo_bin.tum");
  EXPECT_EQ(std::stod(back.at("trajectory.duration")), 16.995148);
  EXPECT_EQ(std::stod(back.at("noise.imu.gyroscope_noise_density")), 1.6968e-4);
  EXPECT_EQ(back.at("noise.events.contrast_threshold"), "[0.2, 0.25]");
  EXPECT_EQ(back.at("noise.events.enabled"), "true");
  EXPECT_EQ(back.at("rate"), "1000.0");
  EXPECT_EQ(back.size(), meta.size());
  // Deterministic: the same map gives the same bytes.
  std::ifstream a(path);
  const std::string first((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
  writeMetaYaml(path, meta);
  std::ifstream b(path);
  const std::string second((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
  EXPECT_EQ(first, second);
  EXPECT_NE(first.find("noise:\n  events:\n    contrast_threshold: [0.2, 0.25]\n"),
            std::string::npos)
      << first;
}

TEST(Dataset, MetaYamlRejectsBadKeysWithoutTouchingTheFile) {
  const auto dir = scratchDir();
  const std::string path = (dir / "meta.yaml").string();
  EXPECT_THROW(writeMetaYaml(path, {{"a", 1.0}, {"a.b", 2.0}}), std::invalid_argument);
  EXPECT_THROW(writeMetaYaml(path, {{"a..b", 1.0}}), std::invalid_argument);
  EXPECT_THROW(writeMetaYaml(path, {{"a b", 1.0}}), std::invalid_argument);
  EXPECT_THROW(writeMetaYaml(path, {{"x", std::nan("")}}), std::invalid_argument);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir));  // no temporary left behind
}

TEST(Dataset, MetaYamlReadErrors) {
  const auto dir = scratchDir();
  const std::string missing = (dir / "meta.yaml").string();
  EXPECT_THROW(readMetaYaml(missing), InputError);
  const std::string bad = writeFile(dir, "bad.yaml", "a: [1, 2\n");
  try {
    readMetaYaml(bad);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":"), std::string::npos) << e.what();
  }
}

// The simulator's side of the contract (minus the HDF5 events), read back by the estimator's.
TEST(Dataset, WrittenDatasetReadsBack) {
  const auto dir = scratchDir();
  const auto p = DatasetPaths::fromDirectory(dir.string());
  core::RigCalibration rig;
  for (int i = 0; i < 2; ++i)
    rig.cam[i].model = core::CameraModel(240, 180, core::Vec4(200, 200, 120, 90),
                                         core::DistortionModel::kRadTan, core::Vec4::Zero());
  rig.cam[1].T_CtoI.p = core::Vec3(0.15, 0, 0);
  writeRigCalibration(p.calib, rig);
  std::vector<core::ImuSample> imu(2000);
  core::Trajectory gt(200);
  for (int i = 0; i < 2000; ++i) {
    imu[i].t = 0.001 * i;
    imu[i].a = core::Vec3(0, 0, 9.81);
  }
  for (int i = 0; i < 200; ++i) {
    gt[i].t = 0.01 * i;
    gt[i].T.p = core::Vec3(0.01 * i, 0, 0);
  }
  writeImuCsv(p.imu, imu);
  writeTumTrajectory(p.groundtruth, gt);
  writeMetaYaml(p.meta, {{"seed", int64_t{7}}});

  EXPECT_NEAR(readRigCalibration(p.calib).baseline(), 0.15, 1e-15);
  ImuCsvReader reader(p.imu);
  std::vector<core::ImuSample> batch;
  EXPECT_EQ(reader.next(0.0995, &batch), 100u);  // t = 0 .. 0.099
  EXPECT_EQ(readTrajectory(p.groundtruth).size(), 200u);
  EXPECT_EQ(readMetaYaml(p.meta).at("seed"), "7");
}

}  // namespace
}  // namespace esvio::io
