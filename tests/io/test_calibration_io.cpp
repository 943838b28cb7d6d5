// Calibration I/O: Kalibr round trip, strict key/shape/rotation checks, and the real ROS
// camera_info pairs and ze rig of shared/data (resolution, intrinsics, baseline, extrinsics).
#include "estimator/io/calibration_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "estimator/io/input_error.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

namespace fs = std::filesystem;
using core::Vec3;
using core::Vec4;
using test::scratchDir;
using test::writeFile;

// f must throw InputError "<file>:<field>: <what>" on one line.
template <class F>
void expectInputError(F&& f, const std::string& file, const std::string& field,
                      const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected '" << field << ": " << what << "'";
  } catch (const InputError& e) {
    const std::string m = e.what();
    const std::string where = field.empty() ? file + ":" : file + ":" + field + ": ";
    EXPECT_NE(m.find(where), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

CalibrationReadOptions quiet() {
  CalibrationReadOptions o;
  o.warn_on_stderr = false;
  return o;
}

core::RigCalibration makeRig() {
  core::RigCalibration rig;
  rig.cam[0].model = core::CameraModel(640, 480, Vec4(553.469, 553.399, 346.653, 216.521),
                                       core::DistortionModel::kRadTan,
                                       Vec4(-0.0935648, 0.194458, 7.64243e-05, 0.00195639));
  rig.cam[1].model = core::CameraModel(346, 260, Vec4(1.0 / 3.0 * 1000, 300.125, 170.5, 130.25),
                                       core::DistortionModel::kEquidistant,
                                       Vec4(0.1, -0.01, 1e-3, -1e-4));
  rig.cam[0].T_CtoI = core::Pose(core::expQuat(Vec3(0.01, -1.5, 0.02)), Vec3(0.05, -0.01, 0.003));
  rig.cam[1].T_CtoI = core::Pose(core::expQuat(Vec3(-0.02, -1.49, 0.0)), Vec3(-0.55, -0.011, 0.0));
  rig.timeshift_cam_imu = -0.0023;
  rig.imu.accelerometer_noise_density = 0.0028;
  rig.imu.accelerometer_random_walk = 0.00086;
  rig.imu.gyroscope_noise_density = 0.00016;
  rig.imu.gyroscope_random_walk = 2.2e-5;
  rig.imu.update_rate = 200.0;
  rig.imu.gravity_magnitude = 9.80665;
  return rig;
}

void expectPoseNear(const core::Pose& a, const core::Pose& b, double tol) {
  EXPECT_LE((a.R() - b.R()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LE((a.p - b.p).cwiseAbs().maxCoeff(), tol);
}

std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Replaces the first occurrence of `from` in the file text.
std::string edited(const std::string& text, const std::string& from, const std::string& to) {
  std::string s = text;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

class KalibrFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratchDir();
    path_ = (dir_ / "calib.yaml").string();
    writeRigCalibration(path_, makeRig());
    text_ = readText(path_);
  }
  // Writes a modified copy and returns its path.
  std::string variant(const std::string& from, const std::string& to) {
    return writeFile(dir_, "calib.yaml", edited(text_, from, to));
  }
  fs::path dir_;
  std::string path_;
  std::string text_;
};

TEST_F(KalibrFile, RoundTrip) {
  const auto rig = makeRig();
  CalibrationReport rep;
  const auto back = readRigCalibration(path_, quiet(), &rep);
  EXPECT_EQ(rep.format, CalibrationFormat::kKalibr);
  EXPECT_TRUE(rep.imu_extrinsics_from_file);
  EXPECT_TRUE(rep.imu_noise_from_file);
  EXPECT_TRUE(rep.warnings.empty());
  for (int i = 0; i < 2; ++i) {
    // Every scalar is bit-exact; poses pass through a 4x4 matrix and an inverse (~1e-16).
    EXPECT_EQ(back.cam[i].model.width(), rig.cam[i].model.width());
    EXPECT_EQ(back.cam[i].model.height(), rig.cam[i].model.height());
    EXPECT_EQ(back.cam[i].model.intrinsics(), rig.cam[i].model.intrinsics());
    EXPECT_EQ(back.cam[i].model.distortion(), rig.cam[i].model.distortion());
    EXPECT_EQ(back.cam[i].model.model(), rig.cam[i].model.model());
    expectPoseNear(back.cam[i].T_CtoI, rig.cam[i].T_CtoI, 1e-15);
  }
  EXPECT_EQ(back.timeshift_cam_imu, rig.timeshift_cam_imu);
  EXPECT_EQ(back.imu.accelerometer_noise_density, rig.imu.accelerometer_noise_density);
  EXPECT_EQ(back.imu.accelerometer_random_walk, rig.imu.accelerometer_random_walk);
  EXPECT_EQ(back.imu.gyroscope_noise_density, rig.imu.gyroscope_noise_density);
  EXPECT_EQ(back.imu.gyroscope_random_walk, rig.imu.gyroscope_random_walk);
  EXPECT_EQ(back.imu.update_rate, rig.imu.update_rate);
  EXPECT_EQ(back.imu.gravity_magnitude, rig.imu.gravity_magnitude);
  // Kalibr/PyYAML need a '.' in floats with an exponent.
  EXPECT_NE(text_.find("gyroscope_random_walk: 2.2e-05"), std::string::npos) << text_;
  EXPECT_NE(text_.find("T_cn_cnm1:"), std::string::npos);
  // Writing what was read gives the same rig again (stable under repeated round trips).
  const std::string again = (dir_ / "again.yaml").string();
  writeRigCalibration(again, back);
  const auto back2 = readKalibrCalibration(again, quiet());
  for (int i = 0; i < 2; ++i) expectPoseNear(back2.cam[i].T_CtoI, rig.cam[i].T_CtoI, 1e-15);
}

TEST_F(KalibrFile, UnknownKeyIsNamed) {
  const std::string p = variant("  intrinsics:", "  intrinsicz:");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.intrinsicz", "unknown key");
}

TEST_F(KalibrFile, UnknownTopLevelKey) {
  const std::string p = variant("\nimu:\n", "\nimu0:\n");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "imu0", "unknown key");
}

TEST_F(KalibrFile, UnknownImuKey) {
  const std::string p = variant("  update_rate:", "  update_rat:");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "imu.update_rat", "unknown key");
}

TEST_F(KalibrFile, MissingKey) {
  const std::string p = variant("  resolution:", "  rostopic: /cam0/events\n  #resolution:");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.resolution", "missing");
}

TEST_F(KalibrFile, WrongListSize) {
  const std::string p = variant("intrinsics: [553.469, ", "intrinsics: [");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.intrinsics",
                   "expected 4 values, found 3");
}

TEST_F(KalibrFile, NotANumber) {
  const std::string p = variant("intrinsics: [553.469,", "intrinsics: [abc,");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.intrinsics[0]",
                   "not a number: 'abc'");
}

TEST_F(KalibrFile, NaN) {
  const std::string p = variant("timeshift_cam_imu: -0.0023", "timeshift_cam_imu: nan");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.timeshift_cam_imu",
                   "not finite");
}

TEST_F(KalibrFile, NonPositiveFocalLength) {
  const std::string p = variant("intrinsics: [553.469,", "intrinsics: [-553.469,");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.intrinsics",
                   "fx must be finite and > 0");
}

TEST_F(KalibrFile, NegativeNoise) {
  const std::string p = variant("gyroscope_noise_density: ", "gyroscope_noise_density: -");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "imu.gyroscope_noise_density",
                   "must be finite and >= 0");
}

TEST_F(KalibrFile, UnsupportedModel) {
  const std::string p = variant("distortion_model: radtan", "distortion_model: fov");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.distortion_model",
                   "unsupported 'fov'");
}

TEST_F(KalibrFile, BadBottomRow) {
  const std::string p = variant("  - [0.0, 0.0, 0.0, 1.0]", "  - [0.0, 0.0, 0.5, 1.0]");
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.T_cam_imu",
                   "last row must be [0, 0, 0, 1]");
}

TEST_F(KalibrFile, TimeshiftsMustAgree) {
  // The second occurrence belongs to cam1.
  const auto first = text_.find("timeshift_cam_imu: -0.0023");
  std::string t = text_;
  const auto second = t.find("timeshift_cam_imu: -0.0023", first + 1);
  t.replace(second, std::string("timeshift_cam_imu: -0.0023").size(), "timeshift_cam_imu: 0.001");
  const std::string p = writeFile(dir_, "calib.yaml", t);
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam1.timeshift_cam_imu",
                   "differs from cam0's");
}

TEST(CalibrationIo, YamlSyntaxErrorNamesTheLine) {
  const std::string p = writeFile(scratchDir(), "calib.yaml", "cam0:\n  intrinsics: [1, 2\n");
  try {
    readRigCalibration(p, quiet());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p + ":"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("YAML syntax error"), std::string::npos) << e.what();
  }
}

TEST(CalibrationIo, MissingFile) {
  const std::string p = (scratchDir() / "calib.yaml").string();
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "", "cannot open");
}

// A hand-written Kalibr file with rotations as Kalibr prints them.
std::string kalibrText(const std::string& R0row0, const std::string& cn) {
  return "cam0:\n"
         "  camera_model: pinhole\n"
         "  intrinsics: [200, 200, 120, 90]\n"
         "  distortion_model: radtan\n"
         "  distortion_coeffs: [0, 0, 0, 0]\n"
         "  resolution: [240, 180]\n"
         "  rostopic: /davis/left/events\n"
         "  cam_overlaps: [1]\n"
         "  T_cam_imu:\n"
         "  - " + R0row0 + "\n"
         "  - [0.0, 1.0, 0.0, 0.0]\n"
         "  - [0.0, 0.0, 1.0, 0.0]\n"
         "  - [0.0, 0.0, 0.0, 1.0]\n"
         "  timeshift_cam_imu: 0.0\n"
         "cam1:\n"
         "  camera_model: pinhole\n"
         "  intrinsics: [200, 200, 120, 90]\n"
         "  distortion_model: equidistant\n"
         "  distortion_coeffs: [0, 0, 0, 0]\n"
         "  resolution: [240, 180]\n"
         "  T_cam_imu:\n"
         "  - [1.0, 0.0, 0.0, -0.15]\n"
         "  - [0.0, 1.0, 0.0, 0.0]\n"
         "  - [0.0, 0.0, 1.0, 0.0]\n"
         "  - [0.0, 0.0, 0.0, 1.0]\n" +
         cn +
         "imu:\n"
         "  accelerometer_noise_density: 0.006\n"
         "  accelerometer_random_walk: 0.0002\n"
         "  gyroscope_noise_density: 0.0004\n"
         "  gyroscope_random_walk: 4.0e-06\n"
         "  update_rate: 200.0\n"
         "  rostopic: /davis/left/imu\n";
}

const std::string kCn =
    "  T_cn_cnm1:\n"
    "  - [1.0, 0.0, 0.0, -0.15]\n"
    "  - [0.0, 1.0, 0.0, 0.0]\n"
    "  - [0.0, 0.0, 1.0, 0.0]\n"
    "  - [0.0, 0.0, 0.0, 1.0]\n";

TEST(CalibrationIo, KalibrOptionalKeysAndConsistentTcnCnm1) {
  const std::string p =
      writeFile(scratchDir(), "calib.yaml", kalibrText("[1.0, 0.0, 0.0, 0.0]", kCn));
  CalibrationReport rep;
  const auto rig = readRigCalibration(p, quiet(), &rep);
  EXPECT_NEAR(rig.baseline(), 0.15, 1e-15);
  EXPECT_EQ(rig.cam[1].model.model(), core::DistortionModel::kEquidistant);
  EXPECT_EQ(rig.imu.gravity_magnitude, core::ImuNoise().gravity_magnitude);  // not in file
  EXPECT_EQ(rig.imu.gyroscope_random_walk, 4.0e-06);
  EXPECT_TRUE(rep.warnings.empty());
}

TEST(CalibrationIo, KalibrTcnCnm1MustAgree) {
  const std::string cn = edited(kCn, "-0.15]", "-0.16]");
  const std::string p =
      writeFile(scratchDir(), "calib.yaml", kalibrText("[1.0, 0.0, 0.0, 0.0]", cn));
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam1.T_cn_cnm1",
                   "disagrees with cam1.T_cam_imu");
}

TEST(CalibrationIo, SlightlyNonOrthonormalRotationIsProjectedWithOneWarning) {
  // 1e-3 off in one element: between 1e-6 and the repair tolerance.
  const std::string p =
      writeFile(scratchDir(), "calib.yaml", kalibrText("[1.001, 0.0, 0.0, 0.0]", ""));
  CalibrationReport rep;
  const auto rig = readRigCalibration(p, quiet(), &rep);
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_NE(rep.warnings[0].find("cam0.T_cam_imu: rotation part is not orthonormal"),
            std::string::npos)
      << rep.warnings[0];
  const core::Mat3 R = rig.cam[0].T_CtoI.R();
  EXPECT_LT((R.transpose() * R - core::Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((R - core::Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-15);  // nearest rotation
}

TEST(CalibrationIo, NonOrthonormalRotationBeyondToleranceIsAnError) {
  const std::string p =
      writeFile(scratchDir(), "calib.yaml", kalibrText("[1.1, 0.0, 0.0, 0.0]", ""));
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.T_cam_imu",
                   "rotation part is not orthonormal");
}

TEST(CalibrationIo, ReflectionIsAnError) {
  const std::string p =
      writeFile(scratchDir(), "calib.yaml", kalibrText("[-1.0, 0.0, 0.0, 0.0]", ""));
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cam0.T_cam_imu", "det <= 0");
}

TEST(CalibrationIo, CameraOnlyCamchainUsesLeftCameraAsImu) {
  std::string t = kalibrText("[1.0, 0.0, 0.0, 0.0]", kCn);
  // Drop both T_cam_imu blocks (5 lines each) and the imu block.
  for (int k = 0; k < 2; ++k) {
    const auto a = t.find("  T_cam_imu:\n");
    auto b = a;
    for (int i = 0; i < 5; ++i) b = t.find('\n', b) + 1;
    t.erase(a, b - a);
  }
  t.erase(t.find("imu:\n"));
  const std::string p = writeFile(scratchDir(), "camchain.yaml", t);
  CalibrationReport rep;
  const auto rig = readRigCalibration(p, quiet(), &rep);
  EXPECT_FALSE(rep.imu_extrinsics_from_file);
  EXPECT_FALSE(rep.imu_noise_from_file);
  EXPECT_EQ(rep.warnings.size(), 2u);
  expectPoseNear(rig.cam[0].T_CtoI, core::Pose(), 0.0);
  EXPECT_NEAR(rig.cam[1].T_CtoI.p.x(), 0.15, 1e-15);
}

// ---- real files ----------------------------------------------------------------------------

fs::path calibDir() { return test::sharedData() / "calib"; }

#define REQUIRE_CALIB(name)                                                      \
  if (!test::haveSharedData() || !fs::exists(calibDir() / (name))) GTEST_SKIP() \
      << "no shared calibration " << (name)

TEST(CalibrationIoRealData, RpgStereo) {
  REQUIRE_CALIB("rpg_stereo_left.yaml");
  CalibrationReport rep;
  const auto rig =
      readRigCalibration((calibDir() / "rpg_stereo_left.yaml").string(), quiet(), &rep);
  EXPECT_EQ(rep.format, CalibrationFormat::kRosCameraInfoPair);
  EXPECT_FALSE(rep.imu_extrinsics_from_file);
  EXPECT_FALSE(rep.imu_noise_from_file);
  EXPECT_EQ(rig.cam[0].model.width(), 240);
  EXPECT_EQ(rig.cam[0].model.height(), 180);
  EXPECT_EQ(rig.cam[0].model.intrinsics(), Vec4(196.639, 196.733, 105.064, 72.4717));
  EXPECT_EQ(rig.cam[1].model.intrinsics(), Vec4(196.426, 196.564, 110.745, 88.1131));
  EXPECT_EQ(rig.cam[0].model.distortion(), Vec4(-0.336733, 0.111789, -0.00140053, -0.000459594));
  EXPECT_NEAR(rig.baseline(), 0.148, 1e-3);
  // Left camera = IMU frame; x_right = T_right_left x_left.
  expectPoseNear(rig.cam[0].T_CtoI, core::Pose(), 0.0);
  EXPECT_NEAR(rig.T_C0toC1().p.x(), -0.1479883582369969, 1e-15);
  // Same result when given the right file.
  const auto rig2 = readRigCalibration((calibDir() / "rpg_stereo_right.yaml").string(), quiet());
  EXPECT_EQ(rig2.cam[0].model.intrinsics(), rig.cam[0].model.intrinsics());
}

TEST(CalibrationIoRealData, DsecTypoIsProjected) {
  REQUIRE_CALIB("dsec_zurich_city_04_a_left.yaml");
  CalibrationReport rep;
  const auto rig = readRosStereoCalibration(
      (calibDir() / "dsec_zurich_city_04_a_left.yaml").string(),
      (calibDir() / "dsec_zurich_city_04_a_right.yaml").string(), quiet(), &rep);
  EXPECT_EQ(rig.cam[0].model.width(), 640);
  EXPECT_EQ(rig.cam[0].model.height(), 480);
  EXPECT_EQ(rig.cam[0].model.intrinsics(), Vec4(553.469, 553.399, 346.653, 216.521));
  EXPECT_EQ(rig.cam[1].model.intrinsics(), Vec4(552.182, 551.445, 336.874, 226.326));
  EXPECT_NEAR(rig.baseline(), 0.60, 1e-3);
  EXPECT_NEAR(rig.baseline(), 0.599033, 1e-6);
  // The typo'd T_right_left (R(2,1) = -0.0187153) is 0.0116 from a rotation: one warning.
  int repairs = 0;
  for (const auto& w : rep.warnings)
    if (w.find("T_right_left: rotation part is not orthonormal") != std::string::npos) ++repairs;
  EXPECT_EQ(repairs, 1);
  const core::Mat3 R = rig.T_C0toC1().R();
  EXPECT_LT((R.transpose() * R - core::Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(R(0, 0), 0.999759, 1e-4);
  // With the literal 1e-2 repair tolerance the file is rejected, naming the field.
  CalibrationReadOptions strict = quiet();
  strict.rotation_repair_tolerance = 1e-2;
  const std::string left = (calibDir() / "dsec_zurich_city_04_a_left.yaml").string();
  expectInputError([&] { readRigCalibration(left, strict); }, left, "T_right_left",
                   "not orthonormal");
}

TEST(CalibrationIoRealData, VectorBodyExtrinsics) {
  REQUIRE_CALIB("vector_left.yaml");
  CalibrationReport rep;
  const auto rig =
      readRigCalibration((calibDir() / "vector_left.yaml").string(), quiet(), &rep);
  EXPECT_TRUE(rep.imu_extrinsics_from_file);
  EXPECT_TRUE(rep.warnings.empty());
  EXPECT_EQ(rig.cam[0].model.width(), 640);
  EXPECT_EQ(rig.cam[0].model.height(), 480);
  EXPECT_EQ(rig.cam[0].model.intrinsics(), Vec4(327.32749, 327.46184, 304.97749, 235.37621));
  EXPECT_EQ(rig.cam[1].model.intrinsics(), Vec4(327.48497, 327.55395, 318.53477, 230.96356));
  EXPECT_EQ(rig.cam[0].model.distortion(), Vec4(-0.031982, 0.041966, -0.000507, -0.001031));
  EXPECT_NEAR(rig.baseline(), 0.17, 1e-3);
  // T_b_c = T_C0toB: left optical centre 0.0825 m left of the body origin, right 0.0875 m right;
  // both look along body +x with image-down = body -z.
  const core::Pose& L = rig.cam[0].T_CtoI;
  const core::Pose& R = rig.cam[1].T_CtoI;
  EXPECT_LT((L.p - Vec3(0.10308, 0.0825, 0.025)).norm(), 1e-12);
  EXPECT_LT((R.p - Vec3(0.10308, -0.0875, 0.025)).norm(), 1e-12);
  EXPECT_LT((L.R() * Vec3::UnitZ() - Vec3::UnitX()).norm(), 1e-12);
  EXPECT_LT((L.R() * Vec3::UnitY() + Vec3::UnitZ()).norm(), 1e-12);
}

TEST(CalibrationIoRealData, VectorFifthCoefficientMustBeZero) {
  REQUIRE_CALIB("vector_left.yaml");
  const auto dir = scratchDir();
  const std::string text = readText((calibDir() / "vector_left.yaml").string());
  const std::string p = writeFile(dir, "x_left.yaml", edited(text, "-0.001031, 0.000000]",
                                                              "-0.001031, 0.01]"));
  writeFile(dir, "x_right.yaml", readText((calibDir() / "vector_right.yaml").string()));
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "distortion_coefficients.data[4]",
                   "must be 0");
}

TEST(CalibrationIoRealData, RosUnknownKeyIsNamed) {
  REQUIRE_CALIB("rpg_stereo_left.yaml");
  const auto dir = scratchDir();
  const std::string text = readText((calibDir() / "rpg_stereo_left.yaml").string());
  const std::string p = writeFile(dir, "x_left.yaml", edited(text, "camera_name:", "camera_nam:"));
  writeFile(dir, "x_right.yaml", readText((calibDir() / "rpg_stereo_right.yaml").string()));
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "camera_nam", "unknown key");
}

TEST(CalibrationIoRealData, IjrrZeRig) {
  REQUIRE_CALIB("ijrr_davis240c.yaml");
  const std::string p = (calibDir() / "ijrr_davis240c.yaml").string();
  const auto cams = readZeCameraRig(p, quiet());
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_EQ(cams[0].model.width(), 240);
  EXPECT_EQ(cams[0].model.height(), 180);
  EXPECT_EQ(cams[0].model.intrinsics(),
            Vec4(199.37143467278824, 199.7078674353677, 133.75438071590816, 113.99216995027632));
  EXPECT_EQ(cams[0].model.distortion()[0], -0.38289915571515265);
  EXPECT_EQ(cams[0].T_CtoI.p, Vec3(0.00674696422488, 0.0007279224709, 0.0342573613538));
  // A mono rig is not a stereo RigCalibration.
  expectInputError([&] { readRigCalibration(p, quiet()); }, p, "cameras", "a stereo rig needs 2");
}

}  // namespace
}  // namespace esvio::io
