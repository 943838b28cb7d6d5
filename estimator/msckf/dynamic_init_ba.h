#pragma once
// Dynamic initialiser, internal: the window's bundle adjustment (steps 1 and 2 of
// dynamic_initializer.h), vision only or with the gyro's relative rotations and the gyro bias.
#include <vector>

#include "estimator/msckf/dynamic_init_geometry.h"
#include "estimator/msckf/dynamic_init_imu.h"
#include "estimator/msckf/dynamic_init_sfm.h"

namespace esvio::msckf::dyninit {

/// Gyro relative rotations for the bundle adjustment: pair k -> k+1 predicts
/// dR_imu(bg) = dR0 Exp(J_bg (bg - bg0)) for dR_vis = R_IktoW^T R_Ik+1toW.
struct GyroPair {
  Mat3 dR0 = Mat3::Identity();
  Mat3 J_bg = Mat3::Zero();
  double sigma = 1.0;  ///< rad
};
struct GyroTerms {
  Mat3 R_ItoC0 = Mat3::Identity();
  Vec3 bg0 = Vec3::Zero();
  std::vector<GyroPair> pairs;  ///< size n - 1
  Vec3 bg = Vec3::Zero();       ///< in: start value, out: estimate
};

/// The gyro terms of the pairs `pre` (preintegrated at bg): sigma of a pair from the gyro noise
/// density over its duration plus `sigma_floor` in quadrature.
GyroTerms makeGyroTerms(const std::vector<Preintegrated>& pre, const Mat3& R_ItoC0, const Vec3& bg,
                        double gyroscope_noise_density, double sigma_floor);

/// Levenberg-Marquardt bundle adjustment of the poses of frames 1..n-1 and of all points (the
/// oldest frame is the gauge; stereo fixes the scale), optionally with the gyro relative
/// rotations and the gyro bias (`gyro`). Observations: those within `gate` px at the start,
/// Huber-weighted (IRLS). Normal equations reduced by the Schur complement on the points (3x3
/// blocks); the reduced system (6 (n-1) [+ 3] square) is solved densely. Why joint: alternating
/// intersection / resection converges far too slowly along the rotation / translation / depth
/// ambiguity of a short window (measured: still moving after 300 rounds). Why the gyro: even at
/// the optimum that ambiguity leaves 1-3 mrad and 5-10 mm per frame at 1 px noise, which the
/// gyro's relative rotations (~0.1 mrad) remove up to a bias ramp.
void bundleAdjust(const StereoGeometry& geo, double huber, double gate, int iterations,
                  std::vector<FrameData>* frames, TrackMap* tracks, GyroTerms* gyro);

}  // namespace esvio::msckf::dyninit
