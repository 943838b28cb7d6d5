#include "simulator/sim/rig_presets.h"

#include <filesystem>
#include <stdexcept>

#include "estimator/io/calibration_io.h"

namespace esvio::sim {

namespace {
using core::Mat3;
using core::Pose;
using core::Vec3;
using core::Vec4;

core::CameraModel radtan(int w, int h, double fx, double fy, double cx, double cy, double k1,
                         double k2, double p1, double p2) {
  return core::CameraModel(w, h, Vec4(fx, fy, cx, cy), core::DistortionModel::kRadTan,
                           Vec4(k1, k2, p1, p2));
}

// Places the right camera from x_right = T_right_left * x_left and the left camera's T_CtoI.
void placeRight(core::RigCalibration* rig, const Mat3& R_LtoR, const Vec3& p_LinR) {
  const Pose T_C0toC1(core::orthonormalize(R_LtoR), p_LinR);
  rig->cam[1].T_CtoI = rig->cam[0].T_CtoI * T_C0toC1.inverse();
}

// Camera looking along body +x with image-down along body -z (VECtor's T_b_c rotation).
Mat3 forwardLookingR_CtoI() {
  Mat3 R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return R;
}
}  // namespace

std::vector<std::string> rigPresetNames() { return {"vector", "dsec", "rpg"}; }

bool rigPreset(const std::string& name, core::RigCalibration* out) {
  core::RigCalibration rig;
  Mat3 R_LtoR;
  Vec3 p_LinR;
  if (name == "vector") {
    rig.cam[0].model = radtan(640, 480, 327.32749, 327.46184, 304.97749, 235.37621, -0.031982,
                              0.041966, -0.000507, -0.001031);
    rig.cam[1].model = radtan(640, 480, 327.48497, 327.55395, 318.53477, 230.96356, -0.026300,
                              0.037995, -0.000513, 0.000167);
    rig.cam[0].T_CtoI = Pose(forwardLookingR_CtoI(), Vec3(0.103080, 0.082500, 0.025000));
    R_LtoR.setIdentity();
    p_LinR = Vec3(-0.17, 0.0, 0.0);
  } else if (name == "dsec") {
    rig.cam[0].model = radtan(640, 480, 553.469, 553.399, 346.653, 216.521, -0.0935648, 0.194458,
                              7.64243e-05, 0.00195639);
    rig.cam[1].model = radtan(640, 480, 552.182, 551.445, 336.874, 226.326, -0.0949368, 0.202115,
                              0.000582129, 0.00145529);
    rig.cam[0].T_CtoI = Pose(forwardLookingR_CtoI(), Vec3(0.0, 0.30, 0.0));
    R_LtoR << 0.999759, -0.0113618, 0.0187657, 0.0114448, 0.999925, -0.0043174, -0.0187153,
        -0.0187153, 0.999815;
    p_LinR = Vec3(-0.599011, -0.00490041, 0.0016045);
  } else if (name == "rpg") {
    rig.cam[0].model = radtan(240, 180, 196.639, 196.733, 105.064, 72.4717, -0.336733, 0.111789,
                              -0.00140053, -0.000459594);
    rig.cam[1].model = radtan(240, 180, 196.426, 196.564, 110.745, 88.1131, -0.346294, 0.12772,
                              -0.000272051, -0.000195801);
    core::Mat4 T_B_C;
    T_B_C << 0.999905117246, -0.0122374970355, 0.00632456886338, 0.00674696422488,
        0.0121780171243, 0.999882045134, 0.00935904469797, 0.0007279224709, -0.00643835413146,
        -0.00928113597812, 0.99993620202, 0.0342573613538, 0.0, 0.0, 0.0, 1.0;
    rig.cam[0].T_CtoI = Pose(core::orthonormalize(T_B_C.block<3, 3>(0, 0)),
                             Vec3(T_B_C.block<3, 1>(0, 3)));
    R_LtoR << 0.9991089760393723, -0.04098010198963204, 0.010093821797214667,
        0.04098846609277917, 0.9991594254283246, -0.000623077121092687, -0.010059803423311134,
        0.0010362522169301642, 0.9999488619606629;
    p_LinR = Vec3(-0.1479883582369969, -0.003289908601915284, 0.0026798262366239016);
  } else {
    return false;
  }
  placeRight(&rig, R_LtoR, p_LinR);
  *out = rig;
  return true;
}

core::RigCalibration rigFromSpec(const std::string& spec, const std::string& flag) {
  core::RigCalibration rig;
  if (rigPreset(spec, &rig)) return rig;
  if (!std::filesystem::exists(spec)) {
    std::string names;
    for (const std::string& n : rigPresetNames()) names += (names.empty() ? "" : ", ") + n;
    throw std::invalid_argument(flag + ": '" + spec + "' is neither a preset (" + names +
                                ") nor a file");
  }
  return io::readRigCalibration(spec);
}

}  // namespace esvio::sim
