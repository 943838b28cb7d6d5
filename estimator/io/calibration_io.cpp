#include "estimator/io/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "estimator/io/calibration_internal.h"
#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"
#include "estimator/io/yaml_strict.h"

// The options, the format detection of readRigCalibration and the helpers every format's reader
// uses (calibration_internal.h); the formats are in calibration_kalibr.cpp, calibration_ros.cpp
// and calibration_ze.cpp.
namespace esvio::io {
namespace calib {

std::string threeDigits(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", x);
  return buf;
}

void Ctx::warn(const std::string& where, const std::string& what) {
  const std::string msg = file() + ":" + where + ": " + what;
  for (const auto& w : rep_->warnings)
    if (w == msg) return;  // once per read
  rep_->warnings.push_back(msg);
  if (opt_.warn_on_stderr) std::cerr << "warning: " << msg << "\n";
}

Mat4 kalibrMatrix(Ctx& c, const YAML::Node& n, const std::string& where) {
  if (!n.IsSequence() || n.size() != 4) c.fail(where, n, "expected 4 rows of 4 numbers");
  Mat4 T;
  for (int r = 0; r < 4; ++r) {
    const auto row = c.numbers(n[r], where + "[" + std::to_string(r) + "]", 4);
    for (int k = 0; k < 4; ++k) T(r, k) = row[k];
  }
  return T;
}

Eigen::MatrixXd shapedMatrix(Ctx& c, const YAML::Node& n, const std::string& where, int rows,
                             int cols) {
  c.allowKeys(n, where, {"rows", "cols", "data"});
  const int64_t r = c.integer(c.required(n, where, "rows"), where + ".rows");
  const int64_t k = c.integer(c.required(n, where, "cols"), where + ".cols");
  if (r != rows || k != cols) {
    c.fail(where, n,
           "expected a " + std::to_string(rows) + "x" + std::to_string(cols) +
               " matrix, declared " + std::to_string(r) + "x" + std::to_string(k));
  }
  const auto d = c.numbers(c.required(n, where, "data"), where + ".data", rows * cols);
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) M(i, j) = d[i * cols + j];
  return M;
}

Mat3 rotation(Ctx& c, const Mat3& R, const std::string& where, const YAML::Node& n) {
  if (R.determinant() <= 0.0) c.fail(where, n, "rotation part has det <= 0 (not a rotation)");
  const Eigen::Vector3d s = Eigen::JacobiSVD<Mat3>(R).singularValues();
  const double dist = (s.array() - 1.0).abs().maxCoeff();
  if (dist <= c.opt().rotation_tolerance) return R;
  if (dist > c.opt().rotation_repair_tolerance) {
    c.fail(where, n,
           "rotation part is not orthonormal (max |singular value - 1| = " + formatDouble(dist) +
               " > " + formatDouble(c.opt().rotation_repair_tolerance) + ")");
  }
  c.warn(where, "rotation part is not orthonormal (max |singular value - 1| = " +
                    formatDouble(dist) + "); projected to the nearest rotation");
  return core::orthonormalize(R);
}

Pose poseFrom4x4(Ctx& c, const Mat4& T, const std::string& where, const YAML::Node& n) {
  const Eigen::RowVector4d bottom(0.0, 0.0, 0.0, 1.0);
  if (T.row(3) != bottom) c.fail(where, n, "last row must be [0, 0, 0, 1]");
  return Pose(rotation(c, T.topLeftCorner<3, 3>(), where, n), Vec3(T.topRightCorner<3, 1>()));
}

Pose poseFrom3x4(Ctx& c, const Mat34& T, const std::string& where, const YAML::Node& n) {
  return Pose(rotation(c, T.leftCols<3>(), where, n), Vec3(T.col(3)));
}

PoseDifference poseDifference(const Pose& A, const Pose& B) {
  return {core::logSO3(A.R().transpose() * B.R()).norm(), (A.p - B.p).norm()};
}

void validateRig(Ctx& c, const core::RigCalibration& rig, const YAML::Node& root) {
  const std::string e = rig.validate();
  if (e.empty()) return;
  const std::size_t colon = e.find(": ");
  if (colon == std::string::npos) c.fail("", root, e);
  c.fail(e.substr(0, colon), YAML::Node(), e.substr(colon + 2));
}

void setReport(CalibrationReport* out, CalibrationReport&& rep) {
  if (out) *out = std::move(rep);
}

void checkOptions(const CalibrationReadOptions& o) {
  const std::string e = o.validate();
  if (!e.empty()) throw std::invalid_argument("CalibrationReadOptions." + e);
}

}  // namespace calib

std::string CalibrationReadOptions::validate() const {
  if (!(rotation_tolerance > 0.0)) return "rotation_tolerance: must be > 0";
  if (!(rotation_repair_tolerance >= rotation_tolerance))
    return "rotation_repair_tolerance: must be >= rotation_tolerance";
  if (!(consistency_tolerance > 0.0)) return "consistency_tolerance: must be > 0";
  return "";
}

std::string toString(CalibrationFormat f) {
  switch (f) {
    case CalibrationFormat::kKalibr:
      return "kalibr";
    case CalibrationFormat::kRosCameraInfoPair:
      return "ros_camera_info_pair";
    case CalibrationFormat::kZeRig:
      return "ze_rig";
  }
  return "unknown";
}

core::RigCalibration readRigCalibration(const std::string& path,
                                        const CalibrationReadOptions& options,
                                        CalibrationReport* report) {
  calib::checkOptions(options);
  const YAML::Node root = yaml::loadFile(path, "calibration file");
  if (!root.IsMap()) throw InputError(path, "", "expected a YAML map at the top level");
  if (root["cam0"].IsDefined()) return readKalibrCalibration(path, options, report);
  if (root["cameras"].IsDefined()) return calib::zeStereoRig(path, root, options, report);
  if (root["image_width"].IsDefined()) {
    bool given_is_left = true;
    const std::string partner = calib::rosPartnerPath(path, &given_is_left);
    if (partner.empty()) {
      throw InputError(path, "",
                       "ROS camera_info file: name must contain _left or _right to find its pair");
    }
    return given_is_left ? readRosStereoCalibration(path, partner, options, report)
                         : readRosStereoCalibration(partner, path, options, report);
  }
  throw InputError(path, "",
                   "unknown calibration format (expected a Kalibr 'cam0', a ze 'cameras' or a "
                   "ROS camera_info 'image_width' key)");
}

}  // namespace esvio::io
