#pragma once
// Builds the body (IMU) trajectory T_ItoW of a simulation from the user's choice:
//   "handheld"          smooth random 6-DoF motion inside the scene's walkable box
//   "driving"           planar road motion starting at the scene's road start
//   <file.tum|file.csv> a recorded trajectory (TUM seconds, or ESIM CSV nanoseconds), fitted by a
//                       C2 spline (resampled and smoothed) and placed into the scene
// Placement of a recorded trajectory: its mean position is moved to the centre of the handheld
// box, orientations kept (recordings are gravity-aligned, z up), then `place` (if any) is applied
// on the left: T_final = place * T_centre * T_recorded. Time starts at 0.
#include <optional>
#include <string>

#include "estimator/core/rig.h"
#include "simulator/motion/se3_spline.h"
#include "simulator/render/scene.h"

namespace esvio::sim {

/// Where motion may happen in a scene, in its world frame (z up).
struct MotionRegion {
  core::Vec3 handheld_center{0.0, 0.0, 1.4};
  core::Vec3 handheld_size{2.0, 2.0, 0.6};
  core::Pose road_start;  ///< driving starts here (on the ground) heading along its +x
  double max_yaw_rate = 0.5;   ///< rad/s; a straight road allows only lane-keeping wander
  double max_road_length = 1e9;  ///< m of road ahead of road_start
};

/// Region from the scene's bounding box: the handheld box keeps 1 m (or a quarter of the extent)
/// from the walls at heights 1.1-1.7 m. Driving: a scene view named "drive" marks the start of a
/// straight road (position on the ground below it, heading = its look direction, yaw rate limited
/// to lane-keeping, road length up to the far end of the bounding box); without it the road starts
/// at the -x end of the box.
MotionRegion motionRegionOf(const render::Scene& scene);

/// Throws std::invalid_argument / io::InputError with a one-line reason (also when a driving run
/// at the generator's top speed would leave the scene's road).
Se3Spline makeTrajectory(const std::string& spec, const MotionRegion& region,
                         const core::RigCalibration& rig, double duration, uint64_t seed,
                         const std::optional<core::Pose>& place = std::nullopt);

}  // namespace esvio::sim
