#pragma once
// MSCKF odometry facade (paper Sec. "MSCKF based Odometry"): feed IMU samples and per-frame
// stereo feature observations, read the state. Per frame:
//   propagate to t_cam + dt -> clone -> add tracks -> keyframe decision (parallax) ->
//   [map points on] lost map points leave, observed ones leave the feature database, tracks
//   spanning the window are set aside as map-point candidates ->
//   MSCKF update with the top-n co-visible lost / oldest-clone features (update without map
//   points) -> [map points on] voxel-based selection -> update with map points -> registration
//   of the candidates with voxel-aware management (updater_map_points.h) ->
//   keyframe: marginalise the oldest clone if the window is full; otherwise drop the new clone.
// Never throws on data: bad samples / observations / frames are dropped and counted in stats().
// An IMU gap longer than propagator.max_gap, a covariance / state that is no longer finite and
// positive, a pose jump beyond physical motion or no features for longer than
// faults.max_featureless_time (fault_monitor.h) resets the filter (counted, with the reason in
// stats().last_fault): it waits for the initialisers again instead of integrating across the gap,
// running on a broken covariance or dead-reckoning on the IMU alone.
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "estimator/core/rig.h"
#include "estimator/msckf/fault_monitor.h"
#include "estimator/msckf/feature_database.h"
#include "estimator/msckf/initializer.h"
#include "estimator/msckf/keyframe_policy.h"
#include "estimator/msckf/propagator.h"
#include "estimator/msckf/state.h"
#include "estimator/msckf/updater_map_points.h"
#include "estimator/msckf/updater_msckf.h"

namespace esvio::msckf {

struct MsckfOptions {
  StateOptions state;            ///< calib_extrinsics / calib_intrinsics / calib_time_offset
  PropagatorOptions propagator;  ///< propagator.noise is replaced by the rig's ImuNoise
  UpdaterOptions updater;
  KeyframeOptions keyframe;
  InitializerOptions initializer;
  MapPointOptions map_points;    ///< the voxel map and the update with map points (off: none)
  FaultOptions faults;           ///< featureless time and motion bounds (fault_monitor.h)
  int max_clones = 11;  ///< sliding-window size (keyframes + the current frame)
  // Prior standard deviations of the calibration states (used when estimated).
  double sigma_ext_rot = 0.02;       ///< rad
  double sigma_ext_pos = 0.02;       ///< m
  double sigma_focal_center = 5.0;   ///< px (fx, fy, cx, cy)
  double sigma_distortion = 0.01;    ///< distortion coefficients
  double sigma_time_offset = 0.01;   ///< s
  std::string validate() const;
};

struct MsckfStats {
  uint64_t imu_accepted = 0;
  uint64_t imu_rejected = 0;          ///< non-finite or out of order
  uint64_t frames_processed = 0;
  uint64_t frames_before_init = 0;   ///< frames fed before the filter was initialised
  InitMethod init_method = InitMethod::kNone;  ///< which initialiser produced the state
  double init_time = 0.0;             ///< IMU time of the initial state (when initialised)
  uint64_t frames_dropped = 0;        ///< out of order, or IMU does not cover the frame
  uint64_t obs_dropped_invalid = 0;   ///< NaN/inf pixel, bad camera index or time mismatch
  uint64_t keyframes = 0;
  uint64_t updates = 0;
  uint64_t features_used = 0;
  uint64_t features_rejected_chi2 = 0;
  uint64_t features_rejected_triangulation = 0;
  /// Faults that reset the filter (it then initialises again from the following frames, as at the
  /// start; nothing is repaired in silence):
  uint64_t imu_gaps = 0;     ///< the IMU has a gap longer than propagator.max_gap before a frame
  /// P or the state became non-finite, P lost positivity, or a pose jump (below)
  uint64_t divergences = 0;
  uint64_t pose_jumps = 0;   ///< divergences that were a pose jump beyond faults.max_speed / rate
  uint64_t featureless = 0;  ///< no features for longer than faults.max_featureless_time
  /// Frames (after initialisation) without a single valid observation: the filter only
  /// propagated the IMU through them (up to faults.max_featureless_time, then it resets).
  uint64_t frames_imu_only = 0;
  double imu_only_max_s = 0.0;  ///< longest IMU-only stretch (frame times, IMU clock) [s]
  uint64_t resets = 0;       ///< imu_gaps + divergences + featureless
  std::string last_fault;    ///< "t <IMU time>: <what>" of the last reset, empty if none
  /// "t <IMU time>: <what>" of every reset, the first kMaxFaultLog of them.
  std::vector<std::string> fault_log;
  static constexpr std::size_t kMaxFaultLog = 100;
  UpdateStats last_update;
  UpdateStats last_map_update;        ///< the update with map points of the last frame
};

class Msckf {
 public:
  /// Throws std::invalid_argument("MsckfOptions.<field>: ..." or "rig.<field>: ...") for invalid
  /// configuration (programming error, not data).
  Msckf(const MsckfOptions& opt, const core::RigCalibration& rig);

  /// Buffers one IMU sample; false when rejected (non-finite or not after the previous one).
  bool feedImu(const core::ImuSample& m);

  /// One stereo frame at camera time t_cam. Observations must carry t == t_cam (else dropped).
  /// Returns true when the frame updated the filter. Before initialisation the frame is buffered
  /// (the newest initializer.dynamic.window seconds) and the initialisers selected by
  /// initializer.mode are tried; the frame that initialises the filter is its first clone.
  bool feedFrame(double t_cam, const std::vector<FeatureObservation>& obs);

  /// Explicit initialisation (e.g. from ground truth in tests): IMU state at imu.t and its 15x15
  /// covariance. The calibration starts at the rig passed to the constructor (or the one given
  /// to setInitialCalibration).
  void initialize(const ImuState& imu, const Mat15& P0);
  /// Replaces the calibration starting point (before initialisation only; e.g. perturbed values).
  void setInitialCalibration(const core::RigCalibration& rig) { rig_ = rig; }

  /// The map-point system (voxel map, selection, management), nullptr when map points are off.
  const MapPointSystem* mapPoints() const { return maps_ ? &*maps_ : nullptr; }

  bool initialized() const { return initialized_; }
  const State& state() const { return state_; }
  /// Current IMU pose T_ItoG at state().imu.t.
  Pose pose() const { return state_.imu.T_ItoG(); }
  const MsckfStats& stats() const { return stats_; }
  const FeatureDatabase& features() const { return db_; }
  const MsckfOptions& options() const { return opt_; }
  /// Why the last initialisation attempt failed ("static: ...; dynamic: ..."), empty after
  /// success.
  const std::string& lastInitFailure() const { return last_init_failure_; }
  /// Largest interval between the buffered IMU samples around IMU time t (0 when the buffer
  /// does not reach t): above propagator.max_gap a state at t would sit inside an IMU gap.
  double imuGapAt(double t_imu) const { return propagator_.largestGap(t_imu, t_imu); }
  /// IMU samples held for propagation / initialisation (bounded while waiting for init).
  std::size_t imuBufferSize() const { return propagator_.buffer().size(); }
  /// What the dynamic initialiser measured in its last run (frames, residuals, |g|, motion).
  const DynamicInitReport& lastDynamicInitReport() const { return dynamic_report_; }

 private:
  /// Buffers the (validated) frame for the dynamic initialiser and tries the initialisers that
  /// initializer.mode allows; true when the filter is now initialised at t_imu.
  bool tryInit(double t_cam, double t_imu, std::vector<FeatureObservation> obs);
  /// Back to the uninitialised filter (state, tracks, keyframe, map points dropped; the IMU
  /// buffer kept), counting the fault.
  void reset(double t_imu, const std::string& why);
  MsckfOptions opt_;
  core::RigCalibration rig_;
  Propagator propagator_;
  UpdaterMsckf updater_;
  KeyframePolicy keyframes_;
  StaticInitializer initializer_;
  DynamicInitializer dynamic_initializer_;
  std::deque<InitFrame> init_frames_;  ///< frames before initialisation (bounded, see tryInit)
  std::string last_init_failure_;
  DynamicInitReport dynamic_report_;
  FaultMonitor monitor_;
  FeatureDatabase db_;
  State state_;
  std::optional<MapPointSystem> maps_;  // optional, not a pointer: a copy of the filter copies it
  bool initialized_ = false;
  double last_frame_t_ = -1e300;
  MsckfStats stats_;
};

}  // namespace esvio::msckf
