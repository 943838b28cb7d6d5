#pragma once
// Private to estimator/io (not installed): what the calibration readers of calibration_io.h
// share. One source file per format: calibration_kalibr.cpp (camchain read + write),
// calibration_ros.cpp (camera_info pair), calibration_ze.cpp (ze / ESIM rig);
// calibration_io.cpp holds the options, the format detection and the helpers below.
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/core/rig.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/yaml_strict.h"

namespace esvio::io::calib {

// "0.00213" for messages: how far off a value is, not its exact bits.
std::string threeDigits(double x);

using core::Mat3;
using core::Mat4;
using core::Pose;
using core::Vec3;
using core::Vec4;
using Mat34 = Eigen::Matrix<double, 3, 4>;

// Reading context: the strict YAML reader (file name for messages), options, and the report
// being filled.
class Ctx : public yaml::Reader {
 public:
  Ctx(std::string file, const CalibrationReadOptions& opt, CalibrationReport* rep)
      : yaml::Reader(std::move(file)), opt_(opt), rep_(rep) {}

  const CalibrationReadOptions& opt() const { return opt_; }
  CalibrationReport& report() { return *rep_; }

  /// Records "file:where: what" in the report (once per read) and prints it on stderr if the
  /// options say so.
  void warn(const std::string& where, const std::string& what);

 private:
  const CalibrationReadOptions& opt_;
  CalibrationReport* rep_;
};

// Kalibr 4x4: a list of four rows of four numbers.
Mat4 kalibrMatrix(Ctx& c, const YAML::Node& n, const std::string& where);

// ROS / ze matrix {rows, cols, data (row-major)}; the declared rows/cols must be rows x cols.
Eigen::MatrixXd shapedMatrix(Ctx& c, const YAML::Node& n, const std::string& where, int rows,
                             int cols);

// Checks that R is a rotation; repairs small departures (see the header).
Mat3 rotation(Ctx& c, const Mat3& R, const std::string& where, const YAML::Node& n);

// A 4x4 [R p; 0 0 0 1] (last row checked) / 3x4 [R p] as a pose, R through rotation().
Pose poseFrom4x4(Ctx& c, const Mat4& T, const std::string& where, const YAML::Node& n);

Pose poseFrom3x4(Ctx& c, const Mat34& T, const std::string& where, const YAML::Node& n);

// Rotation angle [rad] and translation distance [m] between two poses.
struct PoseDifference {
  double angle, distance;
};

PoseDifference poseDifference(const Pose& A, const Pose& B);

// rig.validate() message "cam0.intrinsics: fx must be > 0" -> InputError(file, field, reason).
void validateRig(Ctx& c, const core::RigCalibration& rig, const YAML::Node& root);

// Hands the finished report to the caller (if it asked for one).
void setReport(CalibrationReport* out, CalibrationReport&& rep);

/// Throws std::invalid_argument("CalibrationReadOptions.<field>: ...") for invalid options.
void checkOptions(const CalibrationReadOptions& o);

/// The partner of a ROS camera_info file: "_left" <-> "_right" swapped in the file name (the
/// last occurrence); *given_is_left tells which one path is. "" when the name has neither.
std::string rosPartnerPath(const std::string& path, bool* given_is_left);

/// A ze rig file as a stereo rig: exactly two cameras (cameras[0] left), default IMU noise
/// (warned). `root` is the loaded file.
core::RigCalibration zeStereoRig(const std::string& path, const YAML::Node& root,
                                 const CalibrationReadOptions& options, CalibrationReport* report);

}  // namespace esvio::io::calib
