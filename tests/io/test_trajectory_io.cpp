// TUM / ESIM CSV trajectories: exact round trips, the real ground-truth files of shared/data, and
// one test per kind of bad input, each checking that the message names the file and the line.
#include "estimator/io/trajectory_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "estimator/io/input_error.h"
#include "tests/io/io_test_util.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

namespace fs = std::filesystem;
using test::scratchDir;
using test::writeFile;


core::Trajectory makeTrajectory() {
  core::Trajectory traj;
  // Unix-epoch times (the rpg files) and values with no short decimal form exercise precision.
  double t = 1518195889.204480;
  for (int i = 0; i < 50; ++i) {
    core::StampedPose s;
    s.t = t;
    t += 0.005 + 1e-7 * i;
    const core::Vec3 phi(0.3 * std::sin(0.1 * i), -0.2 + 0.01 * i, 1.0 / 3.0 + i);
    s.T = core::Pose(core::expQuat(phi), core::Vec3(0.1 * i, -1.0 / 7.0, 1e-9 * i + 1234.5678));
    traj.push_back(s);
  }
  return traj;
}

void expectSame(const core::Trajectory& a, const core::Trajectory& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t) << i;
    EXPECT_EQ(a[i].T.p, b[i].T.p) << i;
    EXPECT_EQ(a[i].T.q.coeffs(), b[i].T.q.coeffs()) << i;
  }
}

TEST(TrajectoryIo, TumRoundTripIsBitExact) {
  const auto dir = scratchDir();
  const std::string path = (dir / "traj.txt").string();
  const auto traj = makeTrajectory();
  writeTumTrajectory(path, traj);
  expectSame(traj, readTrajectory(path));
  expectSame(traj, readTrajectory(path, TrajectoryFormat::kTum));
  // Atomic write: only the target is left in the folder.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(TrajectoryIo, TumWriteReplacesExistingFile) {
  const auto dir = scratchDir();
  const std::string path = writeFile(dir, "traj.txt", "garbage that would not parse\n");
  auto traj = makeTrajectory();
  traj.resize(3);
  writeTumTrajectory(path, traj);
  EXPECT_EQ(readTrajectory(path).size(), 3u);
}

TEST(TrajectoryIo, TumWriterRejectsNonFiniteAndKeepsOldFile) {
  const auto dir = scratchDir();
  const std::string path = (dir / "traj.txt").string();
  auto traj = makeTrajectory();
  writeTumTrajectory(path, traj);
  traj[10].T.p.x() = std::nan("");
  EXPECT_THROW(writeTumTrajectory(path, traj), std::invalid_argument);
  EXPECT_EQ(readTrajectory(path).size(), 50u);  // the previous file is untouched
  traj = makeTrajectory();
  traj[5].t = traj[4].t;
  EXPECT_THROW(writeTumTrajectory(path, traj), std::invalid_argument);
}

TEST(TrajectoryIo, TumCommentsBlankLinesCrlfAndNormalisation) {
  const auto dir = scratchDir();
  const std::string path = writeFile(dir, "t.txt",
                                     "# t tx ty tz qx qy qz qw\r\n"
                                     "\r\n"
                                     "1.5 1 2 3 0 0 0 2\r\n"
                                     "  2.5\t4 5 6 0 0 1 1  \n");
  const auto traj = readTrajectory(path);
  ASSERT_EQ(traj.size(), 2u);
  EXPECT_EQ(traj[0].t, 1.5);
  EXPECT_EQ(traj[0].T.p, core::Vec3(1, 2, 3));
  EXPECT_EQ(traj[0].T.q.w(), 1.0);  // (0 0 0 2) normalised
  EXPECT_NEAR(traj[1].T.q.z(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(traj[1].T.q.w(), std::sqrt(0.5), 1e-15);
}

TEST(TrajectoryIo, EsimCsvReadsNanoseconds) {
  const auto dir = scratchDir();
  const std::string path = writeFile(dir, "gt.csv",
                                     "# timestamp, x, y, z, qx, qy, qz, qw\n"
                                     "0,1,2,3,0,0,0,1\n"
                                     "4999161, 1.5, 2.5, 3.5, 0, 0, 0, 1\n"
                                     "59830544472,4,5,6,0,0,0,1\n");
  const auto traj = readTrajectory(path);
  ASSERT_EQ(traj.size(), 3u);
  EXPECT_EQ(traj[0].t, 0.0);
  EXPECT_EQ(traj[1].t, 0.004999161);
  EXPECT_EQ(traj[2].t, 59.830544472);
  EXPECT_EQ(traj[1].T.p, core::Vec3(1.5, 2.5, 3.5));
  // Auto-detection by the comma also works without the .csv extension.
  const std::string other = writeFile(dir, "gt.txt", "0,1,2,3,0,0,0,1\n");
  EXPECT_EQ(readTrajectory(other).size(), 1u);
}

TEST(TrajectoryIo, EsimCsvRoundTrip) {
  const auto dir = scratchDir();
  const std::string path = (dir / "gt.csv").string();
  auto traj = makeTrajectory();
  for (std::size_t i = 0; i < traj.size(); ++i) traj[i].t = 0.005 * static_cast<double>(i);
  writeEsimCsvTrajectory(path, traj);
  const auto back = readTrajectory(path, TrajectoryFormat::kEsimCsv);
  ASSERT_EQ(back.size(), traj.size());
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_NEAR(back[i].t, traj[i].t, 1e-12);  // integer nanoseconds
    EXPECT_EQ(back[i].T.p, traj[i].T.p);
    EXPECT_EQ(back[i].T.q.coeffs(), traj[i].T.q.coeffs());
  }
}

// ---- the real ground-truth files -----------------------------------------------------------

struct RealFile {
  const char* name;
  std::size_t count;
  double t0, x0, y0, z0, qx0, qy0, qz0, qw0;
  double t1, x1, y1, z1, qx1, qy1, qz1, qw1;
};

void checkRealFile(const RealFile& f) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const auto path = test::sharedData() / "trajectories" / f.name;
  if (!fs::exists(path)) GTEST_SKIP() << path << " absent";
  const auto traj = readTrajectory(path.string());
  ASSERT_EQ(traj.size(), f.count);
  const auto& a = traj.front();
  const auto& b = traj.back();
  // Times and positions are stored as parsed; quaternions are normalised (6-digit files).
  EXPECT_EQ(a.t, f.t0);
  EXPECT_EQ(a.T.p, core::Vec3(f.x0, f.y0, f.z0));
  EXPECT_TRUE(a.T.q.coeffs().isApprox(Eigen::Vector4d(f.qx0, f.qy0, f.qz0, f.qw0), 1e-5));
  EXPECT_EQ(b.t, f.t1);
  EXPECT_EQ(b.T.p, core::Vec3(f.x1, f.y1, f.z1));
  EXPECT_TRUE(b.T.q.coeffs().isApprox(Eigen::Vector4d(f.qx1, f.qy1, f.qz1, f.qw1), 1e-5));
  for (const auto& s : traj) EXPECT_NEAR(s.T.q.norm(), 1.0, 1e-15);
}

TEST(TrajectoryIoRealData, RpgStereoBin) {
  checkRealFile({"rpg_stereo_bin.tum", 3400, 1518195889.204480, 1.171450, -0.019713, 1.103249,
                 -0.549891, 0.614514, -0.388741, 0.410942, 1518195906.199628, 1.363617,
                 -0.061720, 1.254720, 0.674435, -0.468664, 0.279945, -0.497114});
}

TEST(TrajectoryIoRealData, RpgStereoBoxes) {
  checkRealFile({"rpg_stereo_boxes.tum", 3000, 1518196269.772422, 1.105146, 0.282389, 1.333383,
                 -0.452224, 0.637465, -0.518134, 0.347374, 1518196284.767452, 1.363036,
                 0.615720, 1.216967, -0.552074, 0.590580, -0.458895, 0.368571});
}

TEST(TrajectoryIoRealData, RpgStereoDesk) {
  checkRealFile({"rpg_stereo_desk.tum", 2600, 1518196816.841400, 1.584154, -0.006458, 1.350787,
                 -0.490073, 0.692275, -0.435762, 0.301157, 1518196829.836539, 1.567574,
                 0.038683, 1.382598, -0.530295, 0.673513, -0.414879, 0.305030});
}

TEST(TrajectoryIoRealData, RpgStereoMonitor) {
  checkRealFile({"rpg_stereo_monitor.tum", 4598, 1518195758.533591, 1.051278, -0.055519,
                 1.033884, -0.582522, 0.623020, -0.382346, 0.355423, 1518195781.518668, 1.309367,
                 -0.500924, 1.053485, 0.674935, -0.584889, 0.281199, -0.351133});
}

TEST(TrajectoryIoRealData, DsecZurichCity04) {
  checkRealFile({"dsec_zurich_city_04.tum", 6205, 36339.513459, 0.353957, -2.676081, -0.238884,
                 0.017486, 0.714091, -0.699412, 0.024317, 36965.248367, -2180.551498,
                 -242.507510, 70.340888, 0.588905, 0.396047, -0.406621, -0.575324});
}

TEST(TrajectoryIoRealData, IjrrPoster6dofEsimCsv) {
  checkRealFile({"ijrr_poster_6dof.csv", 11610, 0.0, 4.43507903856572, -0.45128990518345,
                 1.43650541657918, 0.50650130645761, -0.50109285875347, 0.50530884842631,
                 -0.48685248398779, 59.830544472, 4.16972104654491, -0.29634952151475,
                 1.77445051504281, 0.59808364330809, -0.41294169196618, 0.62319153260430,
                 -0.28880344238555});
}

TEST(TrajectoryIoRealData, RpgBinSurvivesRewrite) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no shared data";
  const auto path = test::sharedData() / "trajectories" / "rpg_stereo_bin.tum";
  if (!fs::exists(path)) GTEST_SKIP();
  const auto traj = readTrajectory(path.string());
  const std::string out = (scratchDir() / "bin.tum").string();
  writeTumTrajectory(out, traj);
  expectSame(traj, readTrajectory(out));
}

// ---- bad input: one test per case -------------------------------------------------------------

const char* kGood = "1 0 0 0 0 0 0 1\n";

TEST(TrajectoryIoErrors, MissingFile) {
  const std::string path = (scratchDir() / "nope.txt").string();
  expectInputError([&] { readTrajectory(path, TrajectoryFormat::kTum); }, path, 0,
                   "cannot open");
}

TEST(TrajectoryIoErrors, MissingColumn) {
  const std::string p =
      writeFile(scratchDir(), "t.txt", std::string(kGood) + "2 0 0 0 0 0 1\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "column 8 (qw) missing");
}

TEST(TrajectoryIoErrors, NotANumber) {
  const std::string p = writeFile(scratchDir(), "t.txt", std::string(kGood) + "2 0 abc 0 0 0 0 1\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "column 3 (ty) is not a number: 'abc'");
}

TEST(TrajectoryIoErrors, NumberWithGarbageSuffix) {
  const std::string p = writeFile(scratchDir(), "t.txt", std::string(kGood) + "2 0 1.5x 0 0 0 0 1\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "column 3 (ty) is not a number: '1.5x'");
}

TEST(TrajectoryIoErrors, TrailingGarbage) {
  const std::string p = writeFile(scratchDir(), "t.txt", std::string(kGood) + "2 0 0 0 0 0 0 1 9\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "trailing garbage after column 8 (qw): '9'");
}

TEST(TrajectoryIoErrors, NaN) {
  const std::string p = writeFile(scratchDir(), "t.txt", std::string(kGood) + "2 nan 0 0 0 0 0 1\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "column 2 (tx) is not finite");
}

TEST(TrajectoryIoErrors, Inf) {
  const std::string p = writeFile(scratchDir(), "t.txt", std::string(kGood) + "2 0 0 -inf 0 0 0 1\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "column 4 (tz) is not finite");
}

TEST(TrajectoryIoErrors, RepeatedTimestamp) {
  const std::string p = writeFile(scratchDir(), "t.txt", std::string(kGood) + kGood);
  expectInputError([&] { readTrajectory(p); }, p, 2, "is not after the previous one");
}

TEST(TrajectoryIoErrors, DecreasingTimestamp) {
  const std::string p = writeFile(scratchDir(), "t.txt",
                                  std::string("# c\n") + kGood + "0.5 0 0 0 0 0 0 1\n");
  expectInputError([&] { readTrajectory(p); }, p, 3, "is not after the previous one");
}

TEST(TrajectoryIoErrors, ZeroNormQuaternion) {
  const std::string p = writeFile(scratchDir(), "t.txt", std::string(kGood) + "2 0 0 0 0 0 0 0\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "quaternion has zero norm");
}

// A last line without an end of line is valid (editors and many tools write that), in both
// formats; a line cut short inside the record is still refused by its column count.
TEST(TrajectoryIoErrors, LastLineWithoutNewlineIsReadButACutOneIsNot) {
  const auto dir = scratchDir();
  const std::string tum = writeFile(dir, "t.txt", std::string(kGood) + "2 0.5 0 0 0 0 0 1");
  const core::Trajectory a = readTrajectory(tum);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[1].t, 2.0);
  EXPECT_EQ(a[1].T.p.x(), 0.5);
  const std::string csv = writeFile(dir, "t.csv", "10,1,2,3,0,0,0,1\r\n20,1,2,3,0,0,0,1");
  const core::Trajectory b = readTrajectory(csv);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[1].t, 20e-9);
  const std::string cut = writeFile(dir, "cut.txt", std::string(kGood) + "2 0.5 0 0 0 0");
  expectInputError([&] { readTrajectory(cut); }, cut, 2, "column 7 (qz) missing");
}

TEST(TrajectoryIoErrors, EsimTimestampNotInteger) {
  const std::string p = writeFile(scratchDir(), "gt.csv", "# timestamp, x, y, z, qx, qy, qz, qw\n"
                                                          "0.5,1,2,3,0,0,0,1\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "column 1 (timestamp) is not an integer");
}

TEST(TrajectoryIoErrors, EsimMissingColumn) {
  const std::string p = writeFile(scratchDir(), "gt.csv", "10,1,2,3,0,0,0,1\n20,1,2,3,0,0\n");
  expectInputError([&] { readTrajectory(p); }, p, 2, "column 7 (qz) missing");
}

TEST(TrajectoryIoErrors, SpaceSeparatedFileReadAsCsv) {
  const std::string p = writeFile(scratchDir(), "gt.csv", "1 0 0 0 0 0 0 1\n");
  expectInputError([&] { readTrajectory(p); }, p, 1, "column 2 (x) missing");
}

}  // namespace
}  // namespace esvio::io
