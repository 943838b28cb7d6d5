#pragma once
// Calibration files -> core::RigCalibration (stereo cameras + IMU extrinsics + IMU noise).
//
// 1. Kalibr camchain (the dataset's calib.yaml; read and written):
//      cam0: / cam1:  camera_model: pinhole, intrinsics: [fx, fy, cx, cy],
//                     distortion_model: radtan|equidistant|none, distortion_coeffs: [4 values],
//                     resolution: [w, h], T_cam_imu: 4x4 rows (= T_ItoC, x_C = T x_I),
//                     timeshift_cam_imu (t_imu = t_cam + shift; must agree between the cameras),
//                     optional rostopic, cam_overlaps, T_cn_cnm1 (4x4, = T_C0toC1 for cam1; it
//                     must agree with the two T_cam_imu).
//      imu:           Kalibr imu.yaml keys accelerometer_noise_density, accelerometer_random_walk,
//                     gyroscope_noise_density, gyroscope_random_walk, update_rate; optional
//                     rostopic, gravity (magnitude, m/s^2).
//    A Kalibr camera-only camchain (no T_cam_imu) is accepted: cam0 becomes the IMU frame and
//    cam1 is placed by T_cn_cnm1. Without the imu block the noise is core::ImuNoise's defaults.
// 2. ROS camera_info pairs "<name>_left.yaml" + "<name>_right.yaml" (ESVO's calib folders):
//      image_width, image_height, camera_matrix {rows, cols, data} (no skew),
//      distortion_model plumb_bob (or equidistant), distortion_coefficients (4 values, or 5 with
//      k3 = 0; the declared rows/cols are not trusted, VECtor's files say 4 and list 5),
//      rectification_matrix/projection_matrix/camera_name (ignored),
//      T_right_left 3x4 (x_right = T x_left), optional T_b_c 3x4.
//    T_b_c (VECtor; its README calls it "body-to-camera"): the numbers show it maps LEFT-camera
//    coordinates into the body frame, x_b = T_b_c x_c, i.e. T_b_c = T_C0toB: its rotation sends
//    the optical axis z_c to body +x (forward) and image-down y_c to body -z, and its translation
//    puts the left camera 0.0825 m to the left (+y) of the body origin and so the right camera
//    0.0875 m to the right, straddling it. We take that body frame as the IMU frame. Without
//    T_b_c the IMU frame is the left camera (T_C0toI = identity), flagged in the report.
// 3. ze / ESIM rig (ijrr_davis240c.yaml): cameras[i].camera {image_width, image_height,
//    type: pinhole, intrinsics {data: fx fy cx cy}, distortion {type: radial-tangential|
//    equidistant|none, parameters {data}}}, cameras[i].T_B_C 4x4 (x_B = T x_C, B = IMU/body).
//
// Rules for every format (the strict YAML layer, yaml_strict.h): unknown keys are errors naming
// the key ("calib.yaml:cam0.intrinsicz: unknown key (line 4); expected ..."), as are repeated
// keys, missing keys, wrong types/sizes, non-finite numbers. A rotation
// whose distance to the nearest rotation, max_i |sigma_i(R) - 1| (singular values), exceeds
// rotation_tolerance is replaced by that rotation (core::orthonormalize) with one warning on
// stderr if the distance is at most rotation_repair_tolerance, else it is an error; det(R) < 0 is
// always an error. All errors are esvio::io::InputError.
//
// Sources: one per format (calibration_kalibr.cpp, calibration_ros.cpp, calibration_ze.cpp);
// calibration_io.cpp has the options, the format detection and the shared helpers
// (calibration_internal.h, private).
#include <string>
#include <vector>

#include "estimator/core/rig.h"

namespace esvio::io {

struct CalibrationReadOptions {
  /// A matrix counts as a rotation when max |sigma_i - 1| <= this.
  double rotation_tolerance = 1e-6;
  /// Repair (project) up to this distance, error beyond. 2e-2 rather than 1e-2: the DSEC
  /// T_right_left (a typo'd element, 0.0187 instead of ~0.0045) is 0.0116 from a rotation.
  double rotation_repair_tolerance = 2e-2;
  /// T_cn_cnm1 vs the two T_cam_imu, and the duplicated T_right_left/T_b_c of a ROS pair, must
  /// agree to this: rotation angle [rad] and translation [m] (ROS pair: largest element
  /// difference). 1e-3, not 1e-6: files rounded to 4 decimals are common, and rounding every
  /// element by up to 5e-5 moves each rotation by up to ~1e-4 rad and each translation by up to
  /// 8.7e-5 m, so the composition of the three transforms disagrees by up to ~3.2e-4 rad and
  /// ~2.6e-4 m + 2.1e-4 |p_cam0| m (measured on random rigs: tests/io/test_calibration_rounding).
  /// 1e-3 (0.06 deg, 1 mm) still catches a hand edit of any consequence; it is below what a
  /// Kalibr calibration is accurate to.
  double consistency_tolerance = 1e-3;
  /// Print warnings (rotation repairs, IMU frame defaulted) on stderr, each once per read call.
  bool warn_on_stderr = true;

  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

enum class CalibrationFormat { kKalibr, kRosCameraInfoPair, kZeRig };
std::string toString(CalibrationFormat f);

/// What a read found out besides the numbers.
struct CalibrationReport {
  CalibrationFormat format = CalibrationFormat::kKalibr;
  /// False when the file had no camera-IMU extrinsics and the IMU frame was set to the left camera.
  bool imu_extrinsics_from_file = true;
  /// False when the file had no IMU noise and core::ImuNoise's defaults were used.
  bool imu_noise_from_file = true;
  /// One line per repair or default ("file:field: ..."), also printed on stderr if enabled.
  std::vector<std::string> warnings;
};

/// Any of the three formats, by content: "cam0" -> Kalibr; "cameras" -> ze rig (must hold two
/// cameras: cameras[0] left); "image_width" -> ROS camera_info, with the partner file found by
/// swapping "_left"/"_right" in the file name (either of the two may be given).
core::RigCalibration readRigCalibration(const std::string& path,
                                        const CalibrationReadOptions& options = {},
                                        CalibrationReport* report = nullptr);

/// Kalibr camchain (+ imu block).
core::RigCalibration readKalibrCalibration(const std::string& path,
                                           const CalibrationReadOptions& options = {},
                                           CalibrationReport* report = nullptr);

/// ROS camera_info stereo pair.
core::RigCalibration readRosStereoCalibration(const std::string& left_path,
                                              const std::string& right_path,
                                              const CalibrationReadOptions& options = {},
                                              CalibrationReport* report = nullptr);

/// ze rig with any number of cameras (ijrr_davis240c.yaml holds one). The report's
/// imu_noise_from_file is false: the format has no IMU noise.
std::vector<core::CameraCalibration> readZeCameraRig(const std::string& path,
                                                     const CalibrationReadOptions& options = {},
                                                     CalibrationReport* report = nullptr);

/// Writes the Kalibr camchain + imu block atomically (temp + rename), numbers in their shortest
/// exact form, so readKalibrCalibration returns the same numbers (rotations to ~1e-16: they pass
/// through a matrix). Also writes cam_overlaps and cam1.T_cn_cnm1 as Kalibr does. Throws
/// std::invalid_argument if rig.validate() fails, std::runtime_error on I/O errors.
void writeRigCalibration(const std::string& path, const core::RigCalibration& rig);

}  // namespace esvio::io
