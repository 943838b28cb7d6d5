#pragma once
// Dynamic initialiser, internal: velocities, gravity and the accelerometer bias from the vision
// poses and the pair preintegration (step 3 of dynamic_initializer.h).
#include <string>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/msckf/dynamic_init_imu.h"
#include "estimator/msckf/dynamic_initializer.h"

namespace esvio::msckf::dyninit {

struct VelocityGravity {
  std::vector<Vec3> v_IinW;        ///< velocity of every frame in W
  Vec3 g_dir = Vec3::Zero();       ///< unit gravity direction in W (after the |g| refinement)
  Vec3 g_W = Vec3::Zero();         ///< gravity * g_dir
  Vec3 ba = Vec3::Zero();          ///< zero when not estimated
  double gravity_magnitude = 0.0;  ///< |g_W| of the unconstrained least squares
};

/// Unknowns [v_0..v_{n-1}, g_W, ba (when opt.estimate_ba)], rows per pair k (weights: the vision
/// position std opt.sigma_vision_position and the IMU velocity std from the accelerometer
/// density, plus the ba prior as noise when ba is not estimated):
///   p_{k+1} - p_k - R_k (dp_k + J_p_ba ba) = v_k dt + g dt^2 / 2,
///   R_k (dv_k + J_v_ba ba) = v_{k+1} - v_k - g dt,      ba / sigma_ba = 0 (prior).
/// First unconstrained (|g_W| must be within max_gravity_error of `gravity`), then with |g|
/// known: g = |g| (b + B dg), B a tangent basis of the current direction b, re-solved four times
/// (VINS-Mono's RefineGravity); v and ba finally re-solved with g fixed. Empty on success, else
/// the reason (out->gravity_magnitude is set once the first solve succeeded).
std::string solveVelocityGravity(const std::vector<Preintegrated>& pre,
                                 const std::vector<Pose>& T_ItoW, double gravity,
                                 double accelerometer_noise_density,
                                 const DynamicInitializerOptions& opt, VelocityGravity* out);

}  // namespace esvio::msckf::dyninit
