#pragma once
// Hook for the second update step of the paper ("State Update with Map Points", eqs. 16-18):
// observations of the global map points held in State::map_points (selected from the voxel map,
// Sec. "Voxel-based Point Selection") refine the whole state after the MSCKF update. The voxel-map
// module implements this interface; Msckf calls it after UpdaterMsckf when one is installed
// (Msckf::setMapPointUpdater), and does nothing otherwise.
#include "estimator/msckf/feature_database.h"
#include "estimator/msckf/state.h"
#include "estimator/msckf/updater_msckf.h"

namespace esvio::msckf {

class UpdaterMapPoints {
 public:
  virtual ~UpdaterMapPoints() = default;
  /// Updates s (map points are in s.map_points with their own covariance blocks) using the
  /// window observations in db. Called once per frame, after the MSCKF update, before the
  /// keyframe decision removes a clone.
  virtual UpdateStats update(State& s, const FeatureDatabase& db) = 0;
};

}  // namespace esvio::msckf
