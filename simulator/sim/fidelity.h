#pragma once
// Event fidelity: one scene, rig, motion and seed simulated twice (fast options vs a dense
// reference) and the signal events compared (simulator/README.md has the measured table).
//   count    : signal events per camera, relative difference to the reference
//   map corr : Pearson correlation of the per-pixel signal-event-count maps
//   dt       : timestamp error of matched events. Events are matched per pixel and polarity in
//              order (the k-th ON event of a pixel in one run with the k-th ON event of that pixel
//              in the other); unmatched surplus events count only in `count`.
#include <array>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "simulator/sim/simulation.h"

namespace esvio::sim {

/// The signal events (label kSignal) of a whole run, per camera, and what the run cost.
struct RunRecord {
  std::array<core::EventArray, 2> events;
  size_t renders = 0;
  double wall_s = 0.0;
};

RunRecord runAndRecord(const SimulationOptions& options, const render::Scene& scene,
                       const Se3Spline& trajectory);

/// `fast` turned into the dense reference of issue 12: linear interpolation with renders at least
/// every 0.1 px of image motion, supersampling 4, no render-rate cap (everything else equal).
SimulationOptions denseReference(SimulationOptions fast);

struct CameraFidelity {
  size_t n_fast = 0, n_ref = 0;
  double count_rel = 0.0;  ///< (n_fast - n_ref) / n_ref
  double map_corr = 0.0;
  size_t matched = 0;
  double dt_median = 0.0, dt_p90 = 0.0;  ///< s, |t_fast - t_ref| of matched events
};

std::array<CameraFidelity, 2> compareRuns(const RunRecord& fast, const RunRecord& ref,
                                          const core::RigCalibration& rig);

}  // namespace esvio::sim
