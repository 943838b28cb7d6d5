#pragma once
// The stereo event-camera rigs of the paper's three datasets, with their real resolution,
// intrinsics, distortion and baseline (numbers copied from the public calibrations of VECtor,
// DSEC zurich_city_04_a and the rpg stereo DAVIS240C pair; the project does not read them at run
// time).
//   vector : 640x480 Prophesee Gen3 pair, 0.17 m baseline, mild radtan; body frame from VECtor's
//            T_b_c (x forward, y left, z up). The default.
//   dsec   : 640x480 Prophesee Gen3.1M pair, 0.60 m baseline (driving); the published
//            T_right_left rotation has a typo'd element and is projected to the nearest rotation;
//            the IMU is placed like VECtor's (camera looking along body +x).
//   rpg    : 240x180 DAVIS240C pair, 0.148 m baseline, strong radtan; IMU frame = the left
//            DAVIS's IMU (T_B_C of the IJRR DAVIS240C calibration).
#include <string>
#include <vector>

#include "estimator/core/rig.h"

namespace esvio::sim {

/// False for an unknown name.
bool rigPreset(const std::string& name, core::RigCalibration* out);
std::vector<std::string> rigPresetNames();

/// A preset name or a calibration file (io::readRigCalibration); throws std::invalid_argument
/// naming `flag` when it is neither.
core::RigCalibration rigFromSpec(const std::string& spec, const std::string& flag = "--rig");

}  // namespace esvio::sim
