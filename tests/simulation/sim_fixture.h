#pragma once
// A small textured room written into a test's scratch folder, and simulation options that keep a
// run short (240x180 rig, no supersampling).
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

#include "simulator/render/obj_writer.h"
#include "simulator/render/procedural_texture.h"
#include "simulator/render/scene.h"
#include "simulator/sim/rig_presets.h"
#include "simulator/sim/simulation.h"
#include "simulator/sim/trajectory_source.h"

namespace esvio::sim::fixture {

/// Writes room.obj/mtl + texture + room.yaml (a 4 x 4 x 3 m room, textured inside) and returns the
/// YAML path.
inline std::filesystem::path writeRoomScene(const std::filesystem::path& dir) {
  cv::imwrite((dir / "wall.png").string(),
              render::makeTexture(render::TextureStyle::kRectangles, 256, 5));
  render::ObjWriter w;
  w.material("wall", "wall.png");
  w.box("wall", {0, 0, 1.5}, {4, 4, 3}, 1.0, /*inward=*/true);
  w.write(dir.string(), "room");
  std::ofstream(dir / "room.yaml") << "name: room\nmeshes:\n  - file: room.obj\n";
  return dir / "room.yaml";
}

/// The VECtor rig scaled down to 160 x 120 (same field of view, distortion and baseline): a run
/// exercises everything at a sixteenth of the render cost.
inline core::RigCalibration smallRig() {
  core::RigCalibration rig;
  rigPreset("vector", &rig);
  for (auto& c : rig.cam) {
    const core::Vec4 F = c.model.intrinsics();
    c.model = core::CameraModel(160, 120, core::Vec4(F[0] / 4, F[1] / 4, (F[2] + 0.5) / 4 - 0.5,
                                                     (F[3] + 0.5) / 4 - 0.5),
                                c.model.model(), c.model.distortion());
  }
  return rig;
}

inline SimulationOptions shortRunOptions(double duration, uint64_t seed) {
  SimulationOptions o;
  o.rig = smallRig();
  o.duration = duration;
  o.seed = seed;
  o.render.supersampling = 1;
  return o;
}

}  // namespace esvio::sim::fixture
