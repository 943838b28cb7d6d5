#pragma once
// Shared set-up of the fidelity tests (test_fidelity.cpp, test_track_fidelity.cpp): the desk
// scene seen by a small rig, hand-held, default noise, so that the dense reference stays cheap.
#include <string>

#include "simulator/render/scene.h"
#include "simulator/sim/noise_config.h"
#include "simulator/sim/rig_presets.h"
#include "simulator/sim/simulation.h"
#include "simulator/sim/trajectory_source.h"

namespace esvio::sim::test {

/// The rpg (DAVIS240) rig scaled to 120 x 90 (same field of view and distortion).
inline core::RigCalibration halfRpgRig() {
  core::RigCalibration rig;
  rigPreset("rpg", &rig);
  for (auto& c : rig.cam) {
    const core::Vec4 F = c.model.intrinsics();
    const double s = 0.5;
    c.model = core::CameraModel(
        120, 90, core::Vec4(F[0] * s, F[1] * s, (F[2] + 0.5) * s - 0.5, (F[3] + 0.5) * s - 0.5),
        c.model.model(), c.model.distortion());
  }
  return rig;
}

inline render::Scene deskScene() {
  return render::Scene::load(std::string(ESVIO_SOURCE_DIR) + "/scenes/desk.yaml");
}

/// halfRpgRig, default noise, `duration` s from t0 + 0.5 s of a hand-held trajectory of
/// `trajectory_duration` s (seed; both seeds equal), returned through *trajectory.
inline SimulationOptions smallDeskRun(const render::Scene& scene, double duration, uint64_t seed,
                                      double trajectory_duration, Se3Spline* trajectory) {
  SimulationOptions opt;
  opt.rig = halfRpgRig();
  const NoiseConfig noise = loadNoiseConfig("default");
  opt.events = noise.events;
  opt.noise = noise.noise;
  opt.duration = duration;
  opt.seed = seed;
  *trajectory =
      makeTrajectory("handheld", motionRegionOf(scene), opt.rig, trajectory_duration, seed);
  opt.t_start = trajectory->t0() + 0.5;
  return opt;
}

}  // namespace esvio::sim::test
