#pragma once
// CPU-side triangle meshes as the renderer uploads them, loaded with assimp (OBJ+MTL, glTF 2.0,
// PLY and whatever else assimp reads). Colours are linear RGB; textures are 8-bit sRGB images
// shared between meshes through a TextureStore.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <set>
#include <string>
#include <vector>

namespace esvio::render {

/// Collects warnings about tolerated defects of input files. Each distinct message is printed once
/// to stderr ("sim_render: warning: ...") and kept, so that tests and tools can inspect them.
class Warnings {
 public:
  void add(const std::string& message);
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  std::vector<std::string> messages_;
  std::set<std::string> seen_;
};

/// Images by resolved file path, each read once. Images are CV_8UC3 in RGB order (OpenCV reads
/// BGR; converted here), row 0 = top row of the file, sRGB-encoded.
class TextureStore {
 public:
  /// Reads the image once and returns its index, or -1 after a warning when it cannot be read.
  int load(const std::filesystem::path& path, Warnings* warnings);
  /// Adds an image decoded elsewhere (embedded glTF textures); key must be unique.
  int add(const std::string& key, const cv::Mat& rgb);
  const cv::Mat& image(int index) const { return images_.at(static_cast<size_t>(index)); }
  size_t size() const { return images_.size(); }

 private:
  std::vector<cv::Mat> images_;
  std::map<std::string, int> index_;
  std::set<std::string> failed_;
};

struct Material {
  Eigen::Vector3f diffuse = Eigen::Vector3f::Constant(1.0f);  ///< linear RGB (MTL Kd, glTF factor)
  int texture = -1;  ///< TextureStore index of the diffuse/base-colour map, -1 = none
};

/// One triangle list in the model frame, with the model's node transforms already applied.
struct MeshPart {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;   ///< unit, same size as positions
  std::vector<Eigen::Vector2f> uvs;       ///< empty when the mesh has none; v = 0 at image top
  std::vector<Eigen::Vector3f> colours;   ///< linear RGB per vertex, empty when none
  std::vector<std::uint32_t> indices;     ///< 3 per triangle
  int material = 0;                       ///< index into Model::materials
};

struct Model {
  std::string file;
  std::vector<MeshPart> parts;
  std::vector<Material> materials;
  size_t triangleCount() const;
};

/// Loads a model file with assimp. Texture paths are resolved relative to the model's folder with
/// resolveTexturePath(); a texture that cannot be found or read gives one warning and the material
/// falls back to its diffuse colour. Throws io::InputError when the file cannot be imported or
/// holds no triangles.
Model loadModel(const std::filesystem::path& file, TextureStore* textures, Warnings* warnings);

/// Finds a texture named in a model file: backslashes become '/', absolute paths are tried as
/// given, relative ones below model_dir; then a case-insensitive match of the file name (MTL
/// files written on Windows often disagree with the disk on "PNG" vs "png"), first in the
/// referenced folder, then in model_dir. Returns an empty path when nothing matches.
std::filesystem::path resolveTexturePath(const std::filesystem::path& model_dir,
                                         const std::string& raw);

}  // namespace esvio::render
