#pragma once
// Random but reproducible ground-truth trajectories for the simulator.
//
// Determinism: a seed fully determines the trajectory on every platform. The engine is
// std::mt19937_64 (its output sequence is fixed by the C++ standard); the uniform and normal
// variates are computed by PortableRng (portable_rng.h), never by std::*_distribution, whose
// algorithms are implementation-defined.
//
// Both generators place control poses directly (no fitting), which gives hard guarantees through
// the convex-hull properties of the cubic B-spline:
//  * positions lie in the convex hull of the 4 active control points  -> box / height bounds;
//  * velocity is a convex combination of (c_{k+1} - c_k) / dt           -> |v| <= speed_max.
#include <cstdint>
#include <string>

#include "simulator/motion/se3_spline.h"

namespace esvio::sim {

/// Smooth hand-held 6-DoF motion inside an axis-aligned box of G (an indoor room scene): the
/// body walks between random targets at a randomly varying speed (never stopping) while the
/// camera looks roughly horizontally (towards the walls), with yaw wandering around the room and
/// bounded pitch/roll.
struct HandheldOptions {
  core::Vec3 box_center{0.0, 0.0, 1.4};  ///< m, in G (z up)
  core::Vec3 box_size{3.0, 3.0, 0.8};    ///< m; p_IinG stays within box_center +- box_size/2
  double duration = 20.0;                ///< s; valid range is [0, >= duration]
  double speed_min = 0.5;                ///< m/s, lower end of the commanded speed
  double speed_max = 1.5;                ///< m/s, hard upper bound on |v_IinG|
  double max_turn_rate = 2.0;            ///< rad/s, max turn rate of the walking direction
  double angular_speed = 1.0;            ///< rad/s, RMS target of |w_IinI|
  double max_pitch = 0.35;               ///< rad, bound on the look direction's elevation
  double max_roll = 0.25;                ///< rad, bound on roll about the look direction
  double knot_dt = 0.1;                  ///< s, spline knot spacing
  /// The body axes that should look forward / point up: the camera's optical axis and "up" (-y
  /// of the image) expressed in I, i.e. R_CtoI * (0,0,1) and R_CtoI * (0,-1,0). The defaults
  /// suit a camera roughly aligned with its IMU (DAVIS-like, T_CtoI ~ identity).
  core::Vec3 look_axis_in_I{0.0, 0.0, 1.0};
  core::Vec3 up_axis_in_I{0.0, -1.0, 0.0};

  /// Empty when valid, else "field: reason" for the first bad field.
  std::string validate() const;
};

/// Throws std::invalid_argument("HandheldOptions.<field>: ...") on invalid options.
Se3Spline handheldTrajectory(const HandheldOptions& options, std::uint64_t seed);

/// Planar road driving on flat ground z = 0 in G. Body/IMU axes: x forward, y left, z up. Starts
/// at the origin heading along +x of G (use Se3Spline::transformed to place it). The road is a
/// sequence of straights and smooth turns (raised-cosine curvature), the speed varies smoothly;
/// the suspension adds pitch from longitudinal and roll from lateral acceleration plus road
/// roughness (heave, pitch, roll at ~1-2 Hz).
struct DrivingOptions {
  double duration = 30.0;                ///< s
  double speed_min = 5.0;                ///< m/s, hard bound on the commanded speed
  double speed_max = 15.0;               ///< m/s, hard bound on |v_IinG|
  double max_yaw_rate = 0.5;             ///< rad/s
  double max_lateral_accel = 3.0;        ///< m/s^2 (v * yaw rate)
  double max_longitudinal_accel = 1.5;   ///< m/s^2
  double imu_height = 1.2;               ///< m, IMU height above the ground z = 0
  double heave_amplitude = 0.01;         ///< m, bound on |z - imu_height|
  double max_pitch = 0.03;               ///< rad, bound on |pitch| (suspension + roughness)
  double max_roll = 0.03;                ///< rad, bound on |roll|
  double knot_dt = 0.1;                  ///< s, spline knot spacing

  std::string validate() const;
};

/// Throws std::invalid_argument("DrivingOptions.<field>: ...") on invalid options.
Se3Spline drivingTrajectory(const DrivingOptions& options, std::uint64_t seed);

}  // namespace esvio::sim
