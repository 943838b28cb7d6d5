#pragma once
// Trajectory files.
//  TUM:      "t tx ty tz qx qy qz qw" per line, t in seconds, '#' comments; the pose is T_ItoG
//            (p_IinG, q_ItoG) for ground truth and estimates alike. This is what evo reads.
//  ESIM CSV: "# timestamp, x, y, z, qx, qy, qz, qw" header, timestamp in nanoseconds.
#include <string>

#include "estimator/core/pose.h"

namespace esvio::io {

enum class TrajectoryFormat { kAuto, kTum, kEsimCsv };

/// Reads a whole trajectory (these files are small: one pose per sample). Throws InputError on
/// malformed lines, NaN, non-unit-normable quaternions, and non-increasing timestamps.
/// kAuto: ".csv" or a comma in the first data line selects ESIM CSV, else TUM.
core::Trajectory readTrajectory(const std::string& path,
                                TrajectoryFormat format = TrajectoryFormat::kAuto);

/// Writes TUM with full double precision (%.9f time, %.9g values), atomically (temp + rename).
void writeTumTrajectory(const std::string& path, const core::Trajectory& traj);

}  // namespace esvio::io
