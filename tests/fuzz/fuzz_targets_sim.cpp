// The simulator's reader target (a separate file: only its fuzz binary and the corpus replay
// link the renderer): scene_yaml, the input as a scene YAML next to a small valid mesh (a unit
// quad, m.obj) it may name, loaded with every model it names (Scene::load).
#include <fstream>

#include "simulator/render/scene.h"
#include "tests/fuzz/fuzz_targets.h"

namespace esvio::fuzz {
namespace fs = std::filesystem;

namespace {

void sceneYaml(const fs::path& dir, const uint8_t* d, std::size_t n) {
  // Written once per folder: a unit quad, so inputs that name it reach placement and scaling.
  static const bool mesh = [&] {
    std::ofstream(dir / "m.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
                                    "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n";
    return true;
  }();
  (void)mesh;
  render::Scene::load(writeInput(dir, "scene.yaml", d, n));
}

}  // namespace

const std::vector<Target>& simTargets() {
  static const std::vector<Target> t = {{"scene_yaml", &sceneYaml}};
  return t;
}

}  // namespace esvio::fuzz
