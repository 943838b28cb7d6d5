// Kalibr camchain (calibration_io.h, format 1): read and write.
#include "estimator/io/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <string>
#include <utility>

#include "estimator/io/calibration_internal.h"
#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"
#include "estimator/io/yaml_strict.h"

namespace esvio::io {
namespace calib {
namespace {

struct KalibrCam {
  core::CameraModel model;
  bool has_T_cam_imu = false;
  Pose T_ItoC;
  bool has_T_cn_cnm1 = false;
  Pose T_prevtoC;
  YAML::Node T_cn_cnm1_node;
  bool has_timeshift = false;
  double timeshift = 0.0;
};

KalibrCam readKalibrCam(Ctx& c, const YAML::Node& n, const std::string& p) {
  c.allowKeys(n, p,
              {"camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution",
               "T_cam_imu", "timeshift_cam_imu", "rostopic", "cam_overlaps", "T_cn_cnm1"});
  KalibrCam cam;
  const std::string model = c.text(c.required(n, p, "camera_model"), p + ".camera_model");
  if (model != "pinhole")
    c.fail(p + ".camera_model", n["camera_model"], "unsupported '" + model + "' (pinhole only)");
  const auto F = c.numbers(c.required(n, p, "intrinsics"), p + ".intrinsics", 4);
  const std::string dname = c.text(c.required(n, p, "distortion_model"), p + ".distortion_model");
  core::DistortionModel dm = core::DistortionModel::kRadTan;
  Vec4 D = Vec4::Zero();
  if (dname == "none") {
    // Kalibr's pinhole-none: no distortion; radtan with zero coefficients is the same model.
    if (n["distortion_coeffs"].IsDefined()) {
      const auto d = c.numbers(n["distortion_coeffs"], p + ".distortion_coeffs", -1);
      for (double v : d)
        if (v != 0.0)
          c.fail(p + ".distortion_coeffs", n["distortion_coeffs"],
                 "must be zeros for distortion_model none");
    }
  } else {
    if (dname != "radtan" && dname != "equidistant")
      c.fail(p + ".distortion_model", n["distortion_model"],
             "unsupported '" + dname + "' (radtan|equidistant|none)");
    core::parseDistortionModel(dname, &dm);
    const auto d = c.numbers(c.required(n, p, "distortion_coeffs"), p + ".distortion_coeffs", 4);
    D = Vec4(d[0], d[1], d[2], d[3]);
  }
  const YAML::Node res = c.required(n, p, "resolution");
  if (!res.IsSequence() || res.size() != 2)
    c.fail(p + ".resolution", res, "expected [width, height]");
  const int64_t w = c.integer(res[0], p + ".resolution[0]");
  const int64_t h = c.integer(res[1], p + ".resolution[1]");
  if (w <= 0 || h <= 0 || w > 65535 || h > 65535)
    c.fail(p + ".resolution", res, "width and height must be in [1, 65535]");
  cam.model = core::CameraModel(static_cast<int>(w), static_cast<int>(h),
                                Vec4(F[0], F[1], F[2], F[3]), dm, D);
  if (n["T_cam_imu"].IsDefined()) {
    cam.has_T_cam_imu = true;
    cam.T_ItoC = poseFrom4x4(c, kalibrMatrix(c, n["T_cam_imu"], p + ".T_cam_imu"), p + ".T_cam_imu",
                             n["T_cam_imu"]);
  }
  if (n["T_cn_cnm1"].IsDefined()) {
    cam.has_T_cn_cnm1 = true;
    cam.T_cn_cnm1_node = n["T_cn_cnm1"];
    cam.T_prevtoC = poseFrom4x4(c, kalibrMatrix(c, n["T_cn_cnm1"], p + ".T_cn_cnm1"),
                                p + ".T_cn_cnm1", n["T_cn_cnm1"]);
  }
  if (n["timeshift_cam_imu"].IsDefined()) {
    cam.has_timeshift = true;
    cam.timeshift = c.number(n["timeshift_cam_imu"], p + ".timeshift_cam_imu");
  }
  if (n["rostopic"].IsDefined()) c.text(n["rostopic"], p + ".rostopic");
  if (n["cam_overlaps"].IsDefined()) {
    const YAML::Node o = n["cam_overlaps"];
    if (!o.IsSequence()) c.fail(p + ".cam_overlaps", o, "expected a list of camera indices");
    for (std::size_t i = 0; i < o.size(); ++i) {
      const int64_t k = c.integer(o[i], p + ".cam_overlaps[" + std::to_string(i) + "]");
      if (k < 0 || k > 1)
        c.fail(p + ".cam_overlaps", o, "camera index " + std::to_string(k) + " not in {0, 1}");
    }
  }
  return cam;
}

core::ImuNoise readImuBlock(Ctx& c, const YAML::Node& n) {
  const std::string p = "imu";
  c.allowKeys(
      n, p,
      {"accelerometer_noise_density", "accelerometer_random_walk", "gyroscope_noise_density",
       "gyroscope_random_walk", "update_rate", "rostopic", "gravity"});
  core::ImuNoise noise;
  auto get = [&](const char* key) {
    return c.number(c.required(n, p, key), yaml::joinPath(p, key));
  };
  noise.accelerometer_noise_density = get("accelerometer_noise_density");
  noise.accelerometer_random_walk = get("accelerometer_random_walk");
  noise.gyroscope_noise_density = get("gyroscope_noise_density");
  noise.gyroscope_random_walk = get("gyroscope_random_walk");
  noise.update_rate = get("update_rate");
  if (n["gravity"].IsDefined()) noise.gravity_magnitude = c.number(n["gravity"], "imu.gravity");
  if (n["rostopic"].IsDefined()) c.text(n["rostopic"], "imu.rostopic");
  const std::string e = noise.validate();
  if (!e.empty()) {
    const std::string field = e.substr(0, e.find(':'));
    const std::string key = field == "gravity_magnitude" ? "gravity" : field;
    c.fail("imu." + key, n[key], e.substr(e.find(':') + 2));
  }
  return noise;
}

core::RigCalibration kalibrFromNode(Ctx& c, const YAML::Node& root) {
  c.allowKeys(root, "", {"cam0", "cam1", "imu"});
  const KalibrCam c0 = readKalibrCam(c, c.required(root, "", "cam0"), "cam0");
  const KalibrCam c1 = readKalibrCam(c, c.required(root, "", "cam1"), "cam1");
  core::RigCalibration rig;
  rig.cam[0].model = c0.model;
  rig.cam[1].model = c1.model;

  if (c0.has_T_cn_cnm1) c.fail("cam0.T_cn_cnm1", c0.T_cn_cnm1_node, "cam0 has no previous camera");
  if (c0.has_T_cam_imu) {
    rig.cam[0].T_CtoI = c0.T_ItoC.inverse();
    if (c1.has_T_cam_imu) {
      rig.cam[1].T_CtoI = c1.T_ItoC.inverse();
    } else if (c1.has_T_cn_cnm1) {
      rig.cam[1].T_CtoI = rig.cam[0].T_CtoI * c1.T_prevtoC.inverse();
    } else {
      c.fail("cam1.T_cam_imu", root["cam1"], "missing (and no T_cn_cnm1 to place cam1)");
    }
  } else {
    if (c1.has_T_cam_imu) c.fail("cam0.T_cam_imu", root["cam0"], "missing while cam1 has one");
    if (!c1.has_T_cn_cnm1)
      c.fail("cam1.T_cn_cnm1", root["cam1"], "missing: no T_cam_imu either, cannot place cam1");
    // Camera-only camchain: the left camera is the IMU frame.
    rig.cam[0].T_CtoI = Pose();
    rig.cam[1].T_CtoI = c1.T_prevtoC.inverse();
    c.report().imu_extrinsics_from_file = false;
    c.warn("cam0.T_cam_imu", "missing: using the left camera (cam0) as the IMU frame");
  }
  // Kalibr writes T_cn_cnm1 next to T_cam_imu; a mismatch means the file was edited by hand.
  if (c1.has_T_cn_cnm1 && c1.has_T_cam_imu) {
    const PoseDifference d = poseDifference(c1.T_prevtoC, rig.T_C0toC1());
    const double tol = c.opt().consistency_tolerance;
    if (d.angle > tol || d.distance > tol) {
      c.fail("cam1.T_cn_cnm1", c1.T_cn_cnm1_node,
             "disagrees with cam1.T_cam_imu * inverse(cam0.T_cam_imu) by " + threeDigits(d.angle) +
                 " rad and " + threeDigits(d.distance) + " m (tolerance " + formatDouble(tol) +
                 " rad and m): correct one of the three transforms, or remove T_cn_cnm1");
    }
  }
  if (c0.has_timeshift) rig.timeshift_cam_imu = c0.timeshift;
  if (c1.has_timeshift) {
    if (c0.has_timeshift && c1.timeshift != c0.timeshift) {
      c.fail("cam1.timeshift_cam_imu", root["cam1"]["timeshift_cam_imu"],
             "differs from cam0's (" + formatDouble(c0.timeshift) +
                 "); the rig model has one camera-IMU time shift");
    }
    rig.timeshift_cam_imu = c1.timeshift;
  }
  if (root["imu"].IsDefined()) {
    rig.imu = readImuBlock(c, root["imu"]);
  } else {
    c.report().imu_noise_from_file = false;
    c.warn("imu", "missing: using default IMU noise");
  }
  validateRig(c, rig, root);
  return rig;
}

// Numbers as yaml::formatDouble writes them (shortest exact, a float to YAML 1.1 readers too).
std::string yamlList(std::initializer_list<double> v, const std::string& what) {
  std::string s = "[";
  bool first = true;
  for (double x : v) {
    if (!first) s += ", ";
    s += yaml::formatDouble(x, what);
    first = false;
  }
  return s + "]";
}

std::string yamlMatrix(const Mat4& T, const std::string& indent, const std::string& what) {
  std::string s;
  for (int r = 0; r < 4; ++r)
    s += indent + "- " + yamlList({T(r, 0), T(r, 1), T(r, 2), T(r, 3)}, what) + "\n";
  return s;
}

}  // namespace
}  // namespace calib

using namespace calib;

core::RigCalibration readKalibrCalibration(const std::string& path,
                                           const CalibrationReadOptions& options,
                                           CalibrationReport* report) {
  checkOptions(options);
  CalibrationReport rep;
  rep.format = CalibrationFormat::kKalibr;
  Ctx c(path, options, &rep);
  const core::RigCalibration rig = kalibrFromNode(c, yaml::loadFile(path, "calibration file"));
  setReport(report, std::move(rep));
  return rig;
}

void writeRigCalibration(const std::string& path, const core::RigCalibration& rig) {
  const std::string e = rig.validate();
  if (!e.empty()) throw std::invalid_argument("writeRigCalibration(" + path + "): " + e);
  const std::string what = "writeRigCalibration(" + path + ")";
  auto num = [&](double x) { return yaml::formatDouble(x, what); };
  std::string s;
  s += "# Stereo event-camera rig, Kalibr camchain layout. T_cam_imu = T_ItoC (x_C = T x_I);\n";
  s +=
      "# T_cn_cnm1 = T_C0toC1; t_imu = t_cam + timeshift_cam_imu [s]. imu: Kalibr imu.yaml noise\n";
  s += "# (continuous time, SI units), gravity magnitude [m/s^2].\n";
  for (int i = 0; i < 2; ++i) {
    const auto& cam = rig.cam[i];
    const auto& m = cam.model;
    const Vec4& F = m.intrinsics();
    const Vec4& D = m.distortion();
    s += "cam" + std::to_string(i) + ":\n";
    s += "  camera_model: pinhole\n";
    s += "  intrinsics: " + yamlList({F[0], F[1], F[2], F[3]}, what) + "\n";
    s += "  distortion_model: " + core::toString(m.model()) + "\n";
    s += "  distortion_coeffs: " + yamlList({D[0], D[1], D[2], D[3]}, what) + "\n";
    s += "  resolution: [" + std::to_string(m.width()) + ", " + std::to_string(m.height()) + "]\n";
    s += "  T_cam_imu:\n" + yamlMatrix(cam.T_CtoI.inverse().matrix(), "  ", what);
    s += "  timeshift_cam_imu: " + num(rig.timeshift_cam_imu) + "\n";
    s += "  cam_overlaps: [" + std::to_string(1 - i) + "]\n";
    if (i == 1) s += "  T_cn_cnm1:\n" + yamlMatrix(rig.T_C0toC1().matrix(), "  ", what);
  }
  const auto& n = rig.imu;
  s += "imu:\n";
  s += "  accelerometer_noise_density: " + num(n.accelerometer_noise_density) + "\n";
  s += "  accelerometer_random_walk: " + num(n.accelerometer_random_walk) + "\n";
  s += "  gyroscope_noise_density: " + num(n.gyroscope_noise_density) + "\n";
  s += "  gyroscope_random_walk: " + num(n.gyroscope_random_walk) + "\n";
  s += "  update_rate: " + num(n.update_rate) + "\n";
  s += "  gravity: " + num(n.gravity_magnitude) + "\n";
  writeTextFileAtomically(path, s);
}

}  // namespace esvio::io
