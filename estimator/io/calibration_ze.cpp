// ze / ESIM camera rig (calibration_io.h, format 3).
#include "estimator/io/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <string>
#include <utility>
#include <vector>

#include "estimator/io/calibration_internal.h"
#include "estimator/io/input_error.h"
#include "estimator/io/yaml_strict.h"

namespace esvio::io {
namespace calib {
namespace {

std::vector<core::CameraCalibration> zeFromNode(Ctx& c, const YAML::Node& root) {
  c.allowKeys(root, "", {"label", "id", "cameras"});
  const YAML::Node cams = c.required(root, "", "cameras");
  if (!cams.IsSequence() || cams.size() == 0) c.fail("cameras", cams, "expected a non-empty list");
  std::vector<core::CameraCalibration> out;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const std::string p = "cameras[" + std::to_string(i) + "]";
    c.allowKeys(cams[i], p, {"camera", "T_B_C"});
    const YAML::Node cam = c.required(cams[i], p, "camera");
    const std::string q = p + ".camera";
    c.allowKeys(cam, q,
                {"label", "id", "line-delay-nanoseconds", "image_height", "image_width", "type",
                 "intrinsics", "distortion"});
    const std::string type = c.text(c.required(cam, q, "type"), q + ".type");
    if (type != "pinhole") c.fail(q + ".type", cam["type"], "unsupported '" + type + "'");
    const int64_t w = c.integer(c.required(cam, q, "image_width"), q + ".image_width");
    const int64_t h = c.integer(c.required(cam, q, "image_height"), q + ".image_height");
    if (w <= 0 || h <= 0 || w > 65535 || h > 65535)
      c.fail(q + ".image_width", cam, "image size must be in [1, 65535]");
    // ze stores vectors as a 4x1 matrix.
    const Eigen::MatrixXd F =
        shapedMatrix(c, c.required(cam, q, "intrinsics"), q + ".intrinsics", 4, 1);
    const YAML::Node dist = c.required(cam, q, "distortion");
    const std::string r = q + ".distortion";
    c.allowKeys(dist, r, {"type", "parameters"});
    const std::string dtype = c.text(c.required(dist, r, "type"), r + ".type");
    core::DistortionModel dm = core::DistortionModel::kRadTan;
    Vec4 D = Vec4::Zero();
    if (dtype != "none") {
      if (dtype == "equidistant") {
        dm = core::DistortionModel::kEquidistant;
      } else if (dtype != "radial-tangential") {
        c.fail(r + ".type", dist["type"],
               "unsupported '" + dtype + "' (radial-tangential|equidistant|none)");
      }
      const Eigen::MatrixXd Dm =
          shapedMatrix(c, c.required(dist, r, "parameters"), r + ".parameters", 4, 1);
      D = Vec4(Dm(0, 0), Dm(1, 0), Dm(2, 0), Dm(3, 0));
    }
    core::CameraCalibration cc;
    cc.model = core::CameraModel(static_cast<int>(w), static_cast<int>(h),
                                 Vec4(F(0, 0), F(1, 0), F(2, 0), F(3, 0)), dm, D);
    const YAML::Node tn = c.required(cams[i], p, "T_B_C");
    const Mat4 T = shapedMatrix(c, tn, p + ".T_B_C", 4, 4);
    cc.T_CtoI = poseFrom4x4(c, T, p + ".T_B_C", tn);  // x_B = T_B_C x_C
    const std::string e = cc.model.validate();
    if (!e.empty()) c.fail(q, cam, e);
    out.push_back(cc);
  }
  return out;
}

}  // namespace

core::RigCalibration zeStereoRig(const std::string& path, const YAML::Node& root,
                                 const CalibrationReadOptions& options, CalibrationReport* report) {
  CalibrationReport rep;
  const auto cams = readZeCameraRig(path, options, &rep);
  if (cams.size() != 2) {
    throw InputError(path, "cameras",
                     "holds " + std::to_string(cams.size()) +
                         " camera(s); a stereo rig needs 2 (readZeCameraRig reads any number)");
  }
  core::RigCalibration rig;
  rig.cam[0] = cams[0];
  rig.cam[1] = cams[1];
  Ctx c(path, options, &rep);
  c.warn("imu", "ze rig has no IMU noise: using default IMU noise");
  validateRig(c, rig, root);
  setReport(report, std::move(rep));
  return rig;
}

}  // namespace calib

using namespace calib;

std::vector<core::CameraCalibration> readZeCameraRig(const std::string& path,
                                                     const CalibrationReadOptions& options,
                                                     CalibrationReport* report) {
  checkOptions(options);
  CalibrationReport rep;
  rep.format = CalibrationFormat::kZeRig;
  rep.imu_noise_from_file = false;
  Ctx c(path, options, &rep);
  auto cams = zeFromNode(c, yaml::loadFile(path, "calibration file"));
  setReport(report, std::move(rep));
  return cams;
}

}  // namespace esvio::io
