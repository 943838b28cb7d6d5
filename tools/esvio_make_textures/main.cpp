// esvio_make_textures: writes the seeded procedural textures (PNG) and the box/quad meshes
// (OBJ+MTL) of the bundled scenes. Same seed => byte-identical files.
//   esvio_make_textures --out scenes --seed 1
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "simulator/render/procedural_texture.h"
#include "tools/common/cli.h"
#include "tools/esvio_make_textures/scene_meshes.h"

namespace {

struct TextureJob {
  const char* name;
  esvio::render::TextureStyle style;
  bool colour;
};

using S = esvio::render::TextureStyle;
const std::vector<TextureJob> kTextures = {
    {"wall_rect", S::kPanels, true},
    {"wall_checker", S::kChecker, false},
    {"wall_blocks", S::kPanels, false},
    {"floor_tiles", S::kTiles, false},
    {"ceiling", S::kTiles, false},
    {"poster_1", S::kText, false},
    {"poster_2", S::kText, false},
    {"poster_3", S::kChecker, true},
    {"wood", S::kPlanks, true},
    {"books", S::kText, true},
    {"crate", S::kPanels, true},
    {"facade_1", S::kFacade, true},
    {"facade_2", S::kFacade, false},
    {"facade_3", S::kFacade, true},
    {"facade_4", S::kFacade, false},
    {"asphalt", S::kAsphalt, false},
    {"pavement", S::kTiles, false},
    {"ground", S::kChecker, false},
    {"sky", S::kSky, false},
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Writes the procedural textures and meshes of the bundled render scenes"};
  std::string out = "scenes";
  std::uint64_t seed = 1;
  int size = 512;
  bool no_meshes = false;
  // Real paint, paper and asphalt differ in reflectance by factors of 2-5, not the 10-100 of a
  // full 0-255 range; 0.5 brings the office handheld run from 132 to ~12 M events/s per camera
  // (scenes/README.md).
  double contrast = 0.5;
  app.add_option("--out", out, "scene folder; writes <out>/textures/*.png and <out>/meshes/*.obj");
  app.add_option("--seed", seed, "random seed")->capture_default_str();
  app.add_option("--size", size, "texture side [px]")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  app.add_option("--contrast", contrast, "scale of every texture's deviation from its mean grey")
      ->check(CLI::Range(0.05, 1.0))
      ->capture_default_str();
  app.add_flag("--no-meshes", no_meshes, "write only the textures");
  namespace fs = std::filesystem;
  namespace tools = esvio::tools;
  const tools::CliOptions cli{.tool = "esvio_make_textures"};
  return tools::runCli(app, argc, argv, cli, [&] {
    const fs::path tex_dir = fs::path(out) / "textures", mesh_dir = fs::path(out) / "meshes";
    fs::create_directories(tex_dir);
    // PNG compression level 9; the encoder is deterministic, so files are reproducible.
    const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 9};
    for (size_t i = 0; i < kTextures.size(); ++i) {
      const TextureJob& j = kTextures[i];
      // One independent stream per texture: adding a texture does not change the others.
      const std::uint64_t s = seed * 0x9E3779B97F4A7C15ull + 0x1000 * (i + 1);
      const cv::Mat img = esvio::render::makeTexture(j.style, size, s, j.colour, contrast);
      const fs::path p = tex_dir / (std::string(j.name) + ".png");
      if (!cv::imwrite(p.string(), img, png))
        throw std::runtime_error("cannot write " + p.string());
      std::cout << p.string() << " (" << toString(j.style) << ", " << fs::file_size(p) / 1024
                << " KiB)\n";
    }
    if (!no_meshes) {
      fs::create_directories(mesh_dir);
      tools::writeSceneMeshes(mesh_dir.string(), seed);
      std::cout << "meshes written to " << mesh_dir.string() << "\n";
    }
    return 0;
  });
}
