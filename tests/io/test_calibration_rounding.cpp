// A Kalibr file rounded to 4 decimals (as people post and copy them) must read, and a real
// disagreement between T_cn_cnm1 and the two T_cam_imu must be refused saying by how much.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>

#include "estimator/io/calibration_io.h"
#include "estimator/io/input_error.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

using core::Vec3;
using core::Vec4;

core::RigCalibration randomRig(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(-3.0, 3.0), lever(-0.5, 0.5);
  // Draws in named locals, last argument first: the order gcc evaluated the former
  // Pose(rotation(), Vec3(lever(rng), lever(rng), lever(rng))) in (argument order is unspecified:
  // clang goes left to right), so the data stay gcc's on every compiler.
  auto rotation = [&] {
    const double z = angle(rng), y = angle(rng), x = angle(rng);
    return core::expQuat(Vec3(x, y, z) / 1.8);
  };
  auto lever_arm = [&] {
    const double z = lever(rng), y = lever(rng), x = lever(rng);
    return Vec3(x, y, z);
  };
  core::RigCalibration rig;
  for (int i = 0; i < 2; ++i)
    rig.cam[i].model = core::CameraModel(640, 480, Vec4(553.469, 553.399, 346.653, 216.521),
                                         core::DistortionModel::kRadTan,
                                         Vec4(-0.0935648, 0.194458, 7.64243e-05, 0.00195639));
  for (int i = 0; i < 2; ++i) {
    const Vec3 p_CinI = lever_arm();  // before the rotation, as gcc evaluated the former call
    rig.cam[i].T_CtoI = core::Pose(rotation(), p_CinI);
  }
  return rig;
}

std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Every number with a fraction or an exponent, printed with 4 decimals.
std::string roundedTo4Decimals(const std::string& text) {
  static const std::regex number(R"(-?\d+(\.\d+)?[eE][-+]?\d+|-?\d+\.\d+)");
  std::string out;
  auto last = text.cbegin();
  for (std::sregex_iterator it(text.begin(), text.end(), number), end; it != end; ++it) {
    out.append(last, text.cbegin() + it->position());
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.4f", std::stod(it->str()));
    out += buf;
    last = text.cbegin() + it->position() + it->length();
  }
  out.append(last, text.cend());
  return out;
}

// "... by A rad and D m ..." of the disagreement message -> (A, D); (-1, -1) if it read.
std::pair<double, double> disagreement(const std::string& path, double tolerance) {
  CalibrationReadOptions o;
  o.warn_on_stderr = false;
  o.consistency_tolerance = tolerance;
  try {
    readKalibrCalibration(path, o);
  } catch (const InputError& e) {
    const std::string m = e.what();
    double a = -1.0, d = -1.0;
    const std::size_t by = m.find("by ");
    EXPECT_NE(by, std::string::npos) << m;
    if (by != std::string::npos) {
      EXPECT_EQ(std::sscanf(m.c_str() + by, "by %lf rad and %lf m", &a, &d), 2) << m;
    }
    return {a, d};
  }
  return {-1.0, -1.0};
}

TEST(CalibrationRounding, FourDecimalFilesReadAndTheDisagreementIsMeasured) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "calib.yaml").string();
  std::mt19937_64 rng(4);
  double max_angle = 0.0, max_distance = 0.0;
  int read_ok = 0, refused_at_1e6 = 0;
  const int n = 40;
  for (int k = 0; k < n; ++k) {
    writeRigCalibration(path, randomRig(rng));
    test::writeFile(dir, "calib.yaml", roundedTo4Decimals(readText(path)));
    CalibrationReadOptions o;
    o.warn_on_stderr = false;  // the rounded rotations are projected, with a warning each
    try {
      readKalibrCalibration(path, o);
      ++read_ok;
    } catch (const InputError& e) {
      ADD_FAILURE() << e.what();
    }
    // The amount, from the message of a read with a tolerance nothing passes.
    const auto [a, d] = disagreement(path, 1e-12);
    max_angle = std::max(max_angle, a);
    max_distance = std::max(max_distance, d);
    refused_at_1e6 += disagreement(path, 1e-6).first >= 0.0;
  }
  std::printf("[4 decimals, %d random rigs] T_cn_cnm1 disagreement max %.3g rad, %.3g m\n", n,
              max_angle, max_distance);
  EXPECT_EQ(read_ok, n);
  // The former tolerance refused (nearly) all of them; the measured worst case sits inside the
  // bound derived in calibration_io.h (3.2e-4 rad, 2.6e-4 + 2.1e-4 * 0.87 m).
  EXPECT_GE(refused_at_1e6, n - 2);
  EXPECT_LT(max_angle, 3.2e-4);
  EXPECT_LT(max_distance, 4.5e-4);
  EXPECT_GT(max_distance, 0.0);
}

TEST(CalibrationRounding, RealDisagreementIsRefusedWithTheAmount) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "calib.yaml").string();
  std::mt19937_64 rng(5);
  writeRigCalibration(path, randomRig(rng));
  std::string text = readText(path);
  // Moves T_cn_cnm1's x translation (last number of its first row) by 3 mm.
  const std::size_t row = text.find("- [", text.find("T_cn_cnm1:"));
  const std::size_t close = text.find(']', row), comma = text.rfind(", ", close);
  ASSERT_NE(row, std::string::npos);
  const double x = std::stod(text.substr(comma + 2, close - comma - 2));
  text.replace(comma + 2, close - comma - 2, std::to_string(x + 0.003));
  test::writeFile(dir, "calib.yaml", text);
  try {
    readKalibrCalibration(path);
    ADD_FAILURE() << "read";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path + ":cam1.T_cn_cnm1: disagrees with cam1.T_cam_imu * "
                            "inverse(cam0.T_cam_imu) by "),
              std::string::npos)
        << m;
    EXPECT_NE(m.find(" rad and 0.003 m (tolerance 0.001 rad and m)"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace esvio::io
