// ROS camera_info stereo pair (calibration_io.h, format 2).
#include "estimator/io/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>
#include <utility>

#include "estimator/io/calibration_internal.h"
#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"
#include "estimator/io/yaml_strict.h"

namespace esvio::io {
namespace calib {
namespace {

struct RosCam {
  core::CameraModel model;
  bool has_T_right_left = false;
  Mat34 T_right_left;
  YAML::Node T_right_left_node;
  bool has_T_b_c = false;
  Mat34 T_b_c;
  YAML::Node T_b_c_node;
};

RosCam readRosCam(Ctx& c, const YAML::Node& n) {
  c.allowKeys(n, "",
              {"image_width", "image_height", "camera_name", "camera_matrix", "distortion_model",
               "distortion_coefficients", "rectification_matrix", "projection_matrix",
               "T_right_left", "T_b_c"});
  RosCam cam;
  const int64_t w = c.integer(c.required(n, "", "image_width"), "image_width");
  const int64_t h = c.integer(c.required(n, "", "image_height"), "image_height");
  if (w <= 0 || h <= 0 || w > 65535 || h > 65535)
    c.fail("image_width", n, "image size must be in [1, 65535]");
  const Eigen::MatrixXd K =
      shapedMatrix(c, c.required(n, "", "camera_matrix"), "camera_matrix", 3, 3);
  if (K(0, 1) != 0.0 || K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0)
    c.fail("camera_matrix", n["camera_matrix"],
           "expected [fx 0 cx; 0 fy cy; 0 0 1] (skew is not modelled)");
  const std::string dname = c.text(c.required(n, "", "distortion_model"), "distortion_model");
  core::DistortionModel dm = core::DistortionModel::kRadTan;
  if (dname == "equidistant") {
    dm = core::DistortionModel::kEquidistant;
  } else if (dname != "plumb_bob") {
    c.fail("distortion_model", n["distortion_model"],
           "unsupported '" + dname + "' (plumb_bob|equidistant)");
  }
  // rows/cols of the coefficients are not trusted (VECtor declares cols: 4 and lists 5 values).
  const YAML::Node dn = c.required(n, "", "distortion_coefficients");
  c.allowKeys(dn, "distortion_coefficients", {"rows", "cols", "data"});
  const auto d = c.numbers(c.required(dn, "distortion_coefficients", "data"),
                           "distortion_coefficients.data", -1);
  if (d.size() != 4 && !(d.size() == 5 && dm == core::DistortionModel::kRadTan))
    c.fail("distortion_coefficients.data", dn["data"],
           "expected 4 values (or 5 for plumb_bob), found " + std::to_string(d.size()));
  if (d.size() == 5 && d[4] != 0.0)
    c.fail("distortion_coefficients.data[4]", dn["data"],
           "k3 = " + formatDouble(d[4]) + " is not modelled (radtan has k1 k2 p1 p2); must be 0");
  cam.model =
      core::CameraModel(static_cast<int>(w), static_cast<int>(h),
                        Vec4(K(0, 0), K(1, 1), K(0, 2), K(1, 2)), dm, Vec4(d[0], d[1], d[2], d[3]));
  // Not needed (we rectify nothing), but their shape is still checked.
  if (n["rectification_matrix"].IsDefined())
    shapedMatrix(c, n["rectification_matrix"], "rectification_matrix", 3, 3);
  if (n["projection_matrix"].IsDefined())
    shapedMatrix(c, n["projection_matrix"], "projection_matrix", 3, 4);
  if (n["camera_name"].IsDefined()) c.text(n["camera_name"], "camera_name");
  if (n["T_right_left"].IsDefined()) {
    cam.has_T_right_left = true;
    cam.T_right_left_node = n["T_right_left"];
    cam.T_right_left = shapedMatrix(c, n["T_right_left"], "T_right_left", 3, 4);
  }
  if (n["T_b_c"].IsDefined()) {
    cam.has_T_b_c = true;
    cam.T_b_c_node = n["T_b_c"];
    cam.T_b_c = shapedMatrix(c, n["T_b_c"], "T_b_c", 3, 4);
  }
  return cam;
}

// A transform both files may carry: use the left's, require the right's to be the same numbers.
bool pairedMatrix(Ctx& cl, Ctx& cr, bool has_l, const Mat34& l, const YAML::Node& nl, bool has_r,
                  const Mat34& r, const YAML::Node& nr, const std::string& key, Mat34* out,
                  Ctx** from, YAML::Node* node) {
  if (has_l && has_r) {
    const double diff = (l - r).cwiseAbs().maxCoeff();
    if (diff > cl.opt().consistency_tolerance)
      cr.fail(key, nr,
              "differs from the one in " + cl.file() + " by up to " + threeDigits(diff) +
                  " in an element (tolerance " + formatDouble(cl.opt().consistency_tolerance) +
                  ")");
  }
  if (has_l) {
    *out = l;
    *from = &cl;
    *node = nl;
    return true;
  }
  if (has_r) {
    *out = r;
    *from = &cr;
    *node = nr;
    return true;
  }
  return false;
}

}  // namespace

std::string rosPartnerPath(const std::string& path, bool* given_is_left) {
  const std::filesystem::path p(path);
  const std::string name = p.filename().string();
  for (const bool left : {true, false}) {
    const std::string from = left ? "_left" : "_right";
    const std::string to = left ? "_right" : "_left";
    const std::size_t pos = name.rfind(from);
    if (pos != std::string::npos) {
      *given_is_left = left;
      std::string partner = name;
      partner.replace(pos, from.size(), to);
      return (p.parent_path() / partner).string();
    }
  }
  return "";
}

}  // namespace calib

using namespace calib;

core::RigCalibration readRosStereoCalibration(const std::string& left_path,
                                              const std::string& right_path,
                                              const CalibrationReadOptions& options,
                                              CalibrationReport* report) {
  checkOptions(options);
  CalibrationReport rep;
  rep.format = CalibrationFormat::kRosCameraInfoPair;
  Ctx cl(left_path, options, &rep);
  Ctx cr(right_path, options, &rep);
  const RosCam L = readRosCam(cl, yaml::loadFile(left_path, "calibration file"));
  const RosCam R = readRosCam(cr, yaml::loadFile(right_path, "calibration file"));

  Mat34 M;
  Ctx* from = nullptr;
  YAML::Node node;
  if (!pairedMatrix(cl, cr, L.has_T_right_left, L.T_right_left, L.T_right_left_node,
                    R.has_T_right_left, R.T_right_left, R.T_right_left_node, "T_right_left", &M,
                    &from, &node))
    throw InputError(left_path, "T_right_left", "missing (in both files of the pair)");
  const Pose T_C0toC1 = poseFrom3x4(*from, M, "T_right_left", node);

  core::RigCalibration rig;
  rig.cam[0].model = L.model;
  rig.cam[1].model = R.model;
  if (pairedMatrix(cl, cr, L.has_T_b_c, L.T_b_c, L.T_b_c_node, R.has_T_b_c, R.T_b_c, R.T_b_c_node,
                   "T_b_c", &M, &from, &node)) {
    rig.cam[0].T_CtoI = poseFrom3x4(*from, M, "T_b_c", node);  // T_b_c = T_C0toB, B := I
  } else {
    rig.cam[0].T_CtoI = Pose();
    rep.imu_extrinsics_from_file = false;
    cl.warn("T_b_c", "no IMU/body extrinsics: using the left camera as the IMU frame");
  }
  rig.cam[1].T_CtoI = rig.cam[0].T_CtoI * T_C0toC1.inverse();
  rep.imu_noise_from_file = false;
  validateRig(cl, rig, YAML::Node());
  setReport(report, std::move(rep));
  return rig;
}

}  // namespace esvio::io
