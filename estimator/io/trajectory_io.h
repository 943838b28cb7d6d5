#pragma once
// Trajectory files.
//  TUM:      "t tx ty tz qx qy qz qw" per line, t in seconds, '#' comments; the pose is T_ItoG
//            (p_IinG, q_ItoG) for ground truth and estimates alike. This is what evo reads.
//  ESIM CSV: "# timestamp, x, y, z, qx, qy, qz, qw" header, timestamp in integer nanoseconds.
// Readers reject, with an InputError "path:LINE: what": a missing file, missing columns, trailing
// garbage, non-numbers, NaN/inf, a quaternion of (near) zero norm (< 1e-6; others are normalised),
// non-increasing timestamps, and a last line cut short (no end of line).
#include <string>

#include "estimator/core/pose.h"

namespace esvio::io {

enum class TrajectoryFormat { kAuto, kTum, kEsimCsv };

/// Reads a whole trajectory (these files are small: one pose per sample).
/// kAuto: ".csv" or a comma in the first data line selects ESIM CSV, else TUM.
core::Trajectory readTrajectory(const std::string& path,
                                TrajectoryFormat format = TrajectoryFormat::kAuto);

/// Writes TUM atomically (temp + rename). Every number is written in the shortest form that
/// reads back bit-identically, so readTrajectory(writeTumTrajectory(x)) == x exactly (the
/// quaternion as stored; Pose keeps it normalised). Throws std::invalid_argument for non-finite
/// values or non-increasing times (the reader would reject the file), std::runtime_error on I/O.
void writeTumTrajectory(const std::string& path, const core::Trajectory& traj);

/// Writes ESIM CSV atomically; times are rounded to integer nanoseconds (the format's unit).
void writeEsimCsvTrajectory(const std::string& path, const core::Trajectory& traj);

}  // namespace esvio::io
