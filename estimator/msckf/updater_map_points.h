#pragma once
// Map points in the filter (paper Secs. "State Update with Map Points", eqs. 17-20, "Voxel-based
// Point Selection", "Voxel-aware Point Management"): persistent 3D points p_FinG in the state
// x_M, indexed by the voxel map (estimator/voxelmap). One MapPointSystem per filter; Msckf calls
// it at fixed places of every frame:
//
//   beginFrame      map points of the state not seen in this frame are marginalised and leave
//                   the map (their track ended), or, with max_dormant, stay dormant until
//                   their id comes back, the budget is full or max_dormant_time runs out; the
//                   observations of the others are taken out of the feature database, so they never
//                   enter the update without map points;
//   registrationCandidates   tracks that span the whole window (seen by the clone about to be
//                   marginalised and by this frame), longest first, up to the room left in the
//                   state: they become map points instead of entering the MSCKF update;
//   [update without map points, UpdaterMsckf]
//   selectAndUpdate selection from the voxel map (seeds: this frame's stereo correspondences
//                   triangulated with the updated pose) and the EKF update with the selected
//                   points' observations in this frame (eqs. 17-20), chi-square gated per point;
//                   a point rejected max_gate_failures times in a row leaves state and map;
//   registerNew     delayed initialisation of the candidates (OpenVINS' StateHelper::initialize):
//                   each track's window observations r = H_x dx + H_f dp + n are rotated by the
//                   QR of H_f into 3 rows that fix the point, [R_f H_x1 r1], and 2m-3 rows
//                   [0 H_x2 r2] without it. The point enters with
//                     p += R_f^-1 r1,  P_ff = R_f^-1 (H_x1 P H_x1^T + s^2 I) R_f^-T,
//                     P_xf = -P H_x1^T R_f^-T
//                   (its exact cross-covariance with the whole state), then all candidates'
//                   [H_x2 r2] rows update the state in one EKF step (the MSCKF update those tracks
//                   would have had); then the management filters register it in the voxel map
//                   or refuse it, and a refused point is marginalised at once (which leaves
//                   exactly the MSCKF update: no measurement is lost or used twice).
// A map point is stored as a global position, so it needs no host clone: the host keyframe is
// bookkeeping (when it was born) and the point stays while it is tracked.
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "estimator/msckf/feature_database.h"
#include "estimator/msckf/state.h"
#include "estimator/msckf/triangulator.h"
#include "estimator/msckf/updater_msckf.h"
#include "estimator/voxelmap/point_manager.h"
#include "estimator/voxelmap/point_selector.h"
#include "estimator/voxelmap/voxel_map.h"

namespace esvio::msckf {

struct MapPointOptions {
  bool enabled = false;  ///< map_points: on | off (off = the filter without map points)
  voxelmap::VoxelMapOptions map;
  voxelmap::SelectionOptions selection;    ///< mode voxel | sequential, budget, neighbourhood
  voxelmap::ManagementOptions management;  ///< enabled: voxel_aware | none
  /// Map points seen in the frame held in the state at once (with dormant points the state holds
  /// up to max_in_state + max_dormant).
  int max_in_state = 25;
  int max_gate_failures = 2;  ///< consecutive chi-square rejections that remove a point
  /// Dormant map points: a point whose track is not seen in a frame may stay in state and map
  /// (not updated), so that a track that comes back with its id (a re-detected corner, a place
  /// seen again) updates the old point with its old information. At most max_dormant of them
  /// (the longest unseen leave first), each for at most max_dormant_time [s]; they do not count
  /// against max_in_state, which bounds the points seen in the frame. 0 = a point leaves as soon
  /// as its track is not seen.
  int max_dormant = 0;
  double max_dormant_time = 30.0;
  /// Keep every registered point that left the map (position when it left) for map output and
  /// map-purity evaluation; off by default so that memory stays flat on long runs.
  bool keep_history = false;
  std::string validate() const;
};

/// A registered map point as it left the map, with the IMU pose estimate of that moment (so that
/// its error can be judged relative to the pose, free of the trajectory's drift).
struct RetiredPoint {
  uint64_t id = 0;
  Vec3 p_FinG = Vec3::Zero();
  int observations = 0;
  double host_time = 0.0;  ///< camera time of its host keyframe
  double t_imu = 0.0;      ///< IMU time it left (a dormant point: when it left, not when last seen)
  Pose T_ItoG;             ///< IMU pose estimate at t_imu
};

/// "voxel" | "sequential"; false for anything else.
bool parseSelectionMode(const std::string& s, voxelmap::SelectionMode* out);
const char* toString(voxelmap::SelectionMode m);

struct MapPointStats {
  uint64_t init_candidates = 0;
  uint64_t init_rejected_triangulation = 0;
  uint64_t init_rejected_chi2 = 0;
  uint64_t initialized = 0;         ///< entered the state (before management)
  uint64_t registered = 0;          ///< kept by the management (in the voxel map)
  uint64_t marginalized_lost = 0;   ///< track ended (or dormant beyond max_dormant_time)
  uint64_t evicted_dormant = 0;     ///< dormant beyond max_dormant (longest unseen first)
  uint64_t reobserved = 0;          ///< dormant points seen again (their track came back)
  uint64_t removed_gate = 0;        ///< repeatedly rejected by the gate
  uint64_t removed_evicted = 0;     ///< replaced by a stronger newcomer
  uint64_t updates = 0;             ///< frames with a map-point update
  uint64_t points_used = 0;         ///< point observations (frames x points) used
  uint64_t points_rejected_chi2 = 0;
  voxelmap::ManagementStats management;
  voxelmap::SelectionStats last_selection;
  int in_state = 0;
  int dormant = 0;  ///< of in_state, not seen in the last frame (as of beginFrame)
};

/// Observation of a map point in the current frame.
struct PointObservation {
  uint64_t id = 0;
  StereoUv uv;
};

class MapPointSystem {
 public:
  MapPointSystem(const MapPointOptions& opt, const UpdaterOptions& updater);

  /// Map points without an observation at t_cam leave state and map; *observed receives the ids
  /// of those that are seen (the caller erases them from its feature database).
  void beginFrame(State& s, double t_cam, const std::vector<FeatureObservation>& obs,
                  std::vector<uint64_t>* observed);
  /// Tracks of db seen at t_oldest and at t_cam, longest first, at most the room in the state.
  std::vector<uint64_t> registrationCandidates(const State& s, const FeatureDatabase& db,
                                               double t_cam, double t_oldest) const;
  /// Selection and update with the map points' observations of this frame.
  UpdateStats selectAndUpdate(State& s, double t_cam);
  /// Delayed initialisation + management of the candidates (their tracks in db, all consumed).
  void registerNew(State& s, const FeatureDatabase& db, const std::vector<uint64_t>& ids,
                   double t_cam);

  const voxelmap::VoxelMap& map() const { return map_; }
  /// Registered points that have left the map (MapPointOptions::keep_history), in leaving order.
  const std::vector<RetiredPoint>& history() const { return history_; }
  const MapPointStats& stats() const { return stats_; }
  const MapPointOptions& options() const { return opt_; }
  /// Wall time [s] of the voxel-map work of the last frame (selection with its seed
  /// triangulation, management, re-bucketing, removals): the paper's Table III column (d).
  double lastVoxelSeconds() const { return voxel_s_; }

 private:
  /// Drops a registered point from state and map (recorded in the history when kept).
  void removePoint(State& s, uint64_t id);
  void rebucket(const State& s);

  MapPointOptions opt_;
  UpdaterOptions upd_opt_;
  UpdaterMsckf linearizer_;
  Triangulator triangulator_;
  ChiSquareTable chi2_;
  voxelmap::VoxelMap map_;
  voxelmap::PointSelector selector_;
  voxelmap::PointManager manager_;
  MapPointStats stats_;
  double voxel_s_ = 0.0;
  /// This frame's observation of feature id, or nullptr.
  const StereoUv* currentObs(uint64_t id) const;
  // This frame's observations (every feature), sorted by id.
  std::vector<std::pair<uint64_t, StereoUv>> current_;
  double t_cam_ = 0.0;
  double t_cam_prev_ = -std::numeric_limits<double>::infinity();  ///< previous beginFrame
  std::vector<voxelmap::Vec3> seeds_;
  std::vector<uint64_t> selected_;
  std::vector<RetiredPoint> history_;
  /// Camera time each map point of the state was last seen.
  std::unordered_map<uint64_t, double> last_seen_;
};

}  // namespace esvio::msckf
