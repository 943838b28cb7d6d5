#pragma once
// What esvio_run writes besides the trajectory, and how a run ends (its exit status).
//
// The output folder (esvio_run --out DIR):
//   trajectory.txt  TUM, T_ItoG in the IMU clock, one pose per processed frame
//   timing.csv      one row per frame: the paper's Table III columns (a)-(d) and their total [ms]
//   map.ply         ASCII PLY of the final voxel-map points (empty but valid with map points off)
//   summary.json    ATE against groundtruth.txt (se3, posyaw), timing statistics, events per
//                   second, features, map size, initialisation (with ground truth also the
//                   initial state's tilt and velocity error, and its bias estimates), faults,
//                   status
//   map_points.csv  with map points on: every map point the run registered (those that left the
//                   map, then those still in it), with the pose estimate of its last moment and
//                   the first observation of its track (for map-purity evaluation: esvio_sweep)
// Everything but timing.csv and summary.json's "timing" object is a function of the inputs and
// options only (no wall-clock field, no date, no host): the same run gives the same bytes.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/msckf/msckf.h"
#include "estimator/pipeline/dataset_runner.h"
#include "estimator/pipeline/odometry.h"
#include "estimator/voxelmap/voxel_map.h"

namespace esvio::tools::run {

double mean(const std::vector<double>& v);
/// core::median and core::quantileLinear (estimator/core/order_statistics.h: numpy's median and
/// default percentile), 0 for an empty vector (no frames).
double median(const std::vector<double>& v);
double percentile(const std::vector<double>& v, double q);
/// mean / median / p90 / p99 / max of per-frame times [ms], their sum [s] and count.
nlohmann::json timingJson(const std::vector<double>& ms, double total_s);

/// timing.csv: a header, then one row per frame (ModuleTiming::frames):
///   t,a_event_processing_ms,b_tracking_ms,c_msckf_odometry_ms,d_voxel_map_ms,total_ms,pose
/// t is the frame's IMU time (camera time + timeshift_cam_imu); pose is 1 when the frame gave a
/// trajectory pose (so the rows with pose 1 are the lines of trajectory.txt, in order).
std::string timingCsv(const pipeline::ModuleTiming& tm);

/// map.ply: ASCII PLY, one vertex per map point in slot order (deterministic), properties
/// x y z (double, global frame, m), ix iy iz (int, voxel key), observations (int, of its
/// track). map == nullptr (map points off) gives the header with "element vertex 0".
std::string mapPly(const voxelmap::VoxelMap* map);

/// The first left-camera observation of a track (Odometry::setFrameObserver): the pixel its
/// feature was detected at, for tracing a map point back to the events under it.
struct TrackBirth {
  double t_cam = 0.0;                  ///< frame time, camera clock [s]
  core::Vec2 uv = core::Vec2::Zero();  ///< raw (distorted) pixel
};
/// Track id -> birth; fed every frame's observations (the first left one of an id is kept).
struct TrackBirths {
  std::map<uint64_t, TrackBirth> births;
  void add(const std::vector<msckf::FeatureObservation>& obs);
};

/// map_points.csv: a header, then one row per registered map point: first the points that left
/// the map (MapPointSystem::history(), in leaving order; needs MapPointOptions::keep_history),
/// then those in the map at the end (slot order, as map.ply):
///   id,state,host_time,t_imu,x,y,z,observations,tx,ty,tz,qx,qy,qz,qw,birth_t,birth_u,birth_v
/// state is "left" or "final"; host_time the camera time of the frame it was registered in;
/// x y z its global position [m] at IMU time t_imu (when it left, or the end of the run:
/// end.t); tx..qw the IMU pose estimate T_ItoG at t_imu (so the point can be judged relative to
/// the pose, free of the trajectory's drift); birth_* the track's first left observation (camera
/// clock, raw pixel; empty fields when the track has none). Doubles in %.17g (exact).
std::string mapPointsCsv(const msckf::MapPointSystem& maps, const core::StampedPose& end,
                         const TrackBirths& births);

/// gt_points.csv of a simulation with --gt-features (id,x,y,z: the true point of each
/// ground-truth track, world frame): id -> p_FinW. Throws io::InputError naming the file and the
/// line of a bad row.
std::map<uint64_t, core::Vec3> readGtPointsCsv(const std::string& path);

/// Map purity against the true points of ground-truth tracks: every registered map point (those
/// that left the map, then those in it at the end; as map_points.csv) against the true point of
/// its track, relative to the pose at its last moment t (free of the trajectory's drift):
///   e = | T_ItoG_est(t)^-1 p_G  -  T_ItoW_true(t)^-1 p_W |,   pure when e <= max(abs_m, rel d)
/// with d = |T_ItoW_true(t)^-1 p_W| its distance; T_ItoW_true(t) interpolated in gt. A point
/// without a true point or outside gt's time span is not evaluated.
/// {"points", "evaluated", "within", "purity", "error_median_m", "error_p90_m", "abs_m", "rel"}.
nlohmann::json gtPointPurityJson(const msckf::MapPointSystem& maps, const core::StampedPose& end,
                                 const core::Trajectory& gt,
                                 const std::map<uint64_t, core::Vec3>& truth, double abs_m = 0.02,
                                 double rel = 0.01);

/// How a run ended; the value is esvio_run's exit status.
enum class Outcome {
  kComplete = 0,            ///< no fault anywhere
  kFailed = 1,              ///< an error (nothing written), or the run ended on a fault
  kCompleteWithFaults = 3,  ///< input-fault warnings or filter resets, but it recovered
};
const char* toString(Outcome o);  // "complete" | "failed" | "complete_with_faults"

struct Status {
  Outcome outcome = Outcome::kComplete;
  std::string reason;  ///< one line for anything but kComplete
};

/// kFailed when the filter was reset (IMU gap, divergence, pose jump, no features) and had not
/// initialised again by the end of the data: the trajectory stops at the fault. Else
/// kCompleteWithFaults when there were input-fault warnings, run-time sensor faults
/// (Odometry::faultWarnings: dropped IMU samples, capped or dark frames, IMU-only stretches) or
/// resets. Else kComplete.
Status runStatus(const pipeline::InputFaults& input, const msckf::MsckfStats& filter,
                 bool initialized_at_end, const std::vector<std::string>& run_faults = {});

/// ATE of est against gt with estimator/eval's defaults (esvio_eval's, evo's association),
/// aligned se3 and posyaw: {"se3": {...}, "posyaw": {...}}; an alignment that cannot be
/// evaluated is {"error": "..."}.
nlohmann::json ateJson(const core::Trajectory& gt, const core::Trajectory& est);
/// The filter's state right after initialisation against the ground truth at its time: tilt
/// [deg] and IMU-frame velocity error [m/s] (both free of the yaw / position gauge), the true
/// speed and the speed ratio (null below 1 mm/s), and the bias estimates; null when t is
/// outside the ground truth.
nlohmann::json initErrorJson(const core::Trajectory& gt, const msckf::ImuState& s);

/// Per-frame feature counts seen by the filter (Odometry::setFrameObserver).
struct FeatureCounts {
  std::vector<double> left;    ///< observations in the left camera per frame
  std::vector<double> stereo;  ///< features seen in both cameras per frame
  void add(const std::vector<msckf::FeatureObservation>& obs);
};

struct SummaryInputs {
  std::string dataset;
  const pipeline::PipelineOptions* options = nullptr;
  const pipeline::Odometry* odometry = nullptr;
  const pipeline::DatasetRunner* runner = nullptr;
  const FeatureCounts* features = nullptr;
  /// Ground truth (empty: no ATE) and why there is none.
  const core::Trajectory* groundtruth = nullptr;
  std::string groundtruth_note;
  Status status;
  double wall_s = 0.0;
};

/// The fault blocks of the --stats file, one writer each; summary.json's "faults" is made of
/// them (faultsJson), so a counter is read out of its struct in one place.
///   msckfJson       "msckf": the filter's counters (MsckfStats), its resets and their log
///   inputFaultsJson "input_faults": what DatasetRunner found in the inputs before the run
///   runFaultsJson   "run_faults": the sensor faults Odometry handled during the run, per camera
///                   ([left, right] pairs), and its warnings (Odometry::faultWarnings)
nlohmann::json msckfJson(const msckf::MsckfStats& fs);
nlohmann::json inputFaultsJson(const pipeline::InputFaults& in);
nlohmann::json runFaultsJson(const pipeline::OdometryStats& st,
                             const std::vector<std::string>& warnings);
/// summary.json's "faults": input_warnings, the filter's resets by kind and their log, its
/// dropped input, and the run-time sensor faults with the camera pairs summed.
nlohmann::json faultsJson(const nlohmann::json& msckf, const nlohmann::json& input,
                          const nlohmann::json& run);

/// summary.json (see the top of this file); only its "timing" object holds wall-clock values.
nlohmann::json summaryJson(const SummaryInputs& in);

}  // namespace esvio::tools::run
