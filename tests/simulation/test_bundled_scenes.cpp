#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/trajectory_io.h"
#include "tests/test_util.h"

using namespace esvio;
namespace fs = std::filesystem;

// Every bundled scene, with the rig and motion it was made for, simulates through esvio_sim into
// a dataset that the readers load back with the counts the tool reported in meta.yaml.
struct BundledCase {
  const char* scene;
  const char* rig;
  const char* trajectory;
};

class BundledScene : public ::testing::TestWithParam<BundledCase> {};

TEST_P(BundledScene, SimulatesToADatasetTheReadersLoad) {
  const BundledCase c = GetParam();
  const std::string tool = std::string(ESVIO_TOOLS_DIR) + "/esvio_sim";
  ASSERT_TRUE(fs::exists(tool));
  const auto dir = test::scratchDir();
  const std::string out = (dir / "ds").string();
  const std::string cmd = tool + " --scene " + (test::sourceDir() / "scenes" / c.scene).string() +
                          ".yaml --rig " + c.rig + " --trajectory " + c.trajectory +
                          " --duration 0.02 --noise default --seed 7 --supersampling 1"
                          " --max-render-rate 1000 --quiet --out " +
                          out + " > " + (dir / "log.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const io::DatasetPaths paths = io::DatasetPaths::fromDirectory(out);
  paths.checkComplete();
  const auto meta = io::readMetaYaml(paths.meta);
  const core::RigCalibration rig = io::readRigCalibration(paths.calib);
  for (int i = 0; i < 2; ++i) {
    io::DsecEventReader r(i == 0 ? paths.events_left : paths.events_right, rig.cam[i].model.width(),
                          rig.cam[i].model.height());
    EXPECT_EQ(std::to_string(r.size()),
              meta.at(i == 0 ? "stats.events_left" : "stats.events_right"));
    EXPECT_GT(r.size(), 1000u) << "a textured scene in motion gives events";
    io::DsecLabelReader l(i == 0 ? paths.labels_left : paths.labels_right);
    EXPECT_EQ(l.size(), r.size());
    // Stream the whole file: every chunk is validated (order, bounds, polarity).
    core::EventArray chunk;
    size_t n = 0;
    while (r.next(chunk, 100000)) n += chunk.size();
    EXPECT_EQ(n, r.size());
  }
  io::ImuCsvReader imu(paths.imu);
  core::ImuSample s;
  size_t n_imu = 0;
  while (imu.next(&s)) ++n_imu;
  EXPECT_EQ(n_imu, 21u);                                        // 1 kHz over 0.02 s, both ends
  EXPECT_EQ(io::readTrajectory(paths.groundtruth).size(), 5u);  // 200 Hz
}

INSTANTIATE_TEST_SUITE_P(Scenes, BundledScene,
                         ::testing::Values(BundledCase{"office", "vector", "handheld"},
                                           BundledCase{"street", "dsec", "driving"},
                                           BundledCase{"desk", "rpg", "handheld"}),
                         [](const auto& info) { return std::string(info.param.scene); });
