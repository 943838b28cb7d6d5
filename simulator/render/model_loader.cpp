#include <Eigen/LU>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <cctype>
#include <cmath>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "estimator/io/input_error.h"
#include "simulator/render/model.h"

namespace esvio::render {
namespace fs = std::filesystem;

void Warnings::add(const std::string& message) {
  if (!seen_.insert(message).second) return;
  messages_.push_back(message);
  std::cerr << "sim_render: warning: " << message << "\n";
}

namespace {

cv::Mat toRgb8(const cv::Mat& img) {
  cv::Mat m = img;
  if (m.depth() != CV_8U) {
    const double scale = m.depth() == CV_16U ? 1.0 / 257.0 : (m.depth() == CV_32F ? 255.0 : 1.0);
    m.convertTo(m, CV_8U, scale);
  }
  cv::Mat rgb;
  if (m.channels() == 1)
    cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB);
  else if (m.channels() == 4)
    cv::cvtColor(m, rgb, cv::COLOR_BGRA2RGB);
  else
    cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

fs::path findCaseInsensitive(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return {};
  const std::string want = lower(name);
  fs::path best;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    // Take the lexicographically first match so the choice does not depend on directory order.
    if (lower(e.path().filename().string()) == want && (best.empty() || e.path() < best))
      best = e.path();
  }
  return best;
}

// Node transforms of assimp are row-major 4x4 with column vectors (x' = M x).
Eigen::Matrix4d toEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d M;
  M << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return M;
}

float srgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

class Loader {
 public:
  Loader(const fs::path& file, TextureStore* textures, Warnings* warnings)
      : file_(file), dir_(file.parent_path()), textures_(textures), warnings_(warnings) {
    const std::string ext = lower(file.extension().string());
    // glTF stores vertex colours linearly (spec 3.7.2.1); PLY/OBJ colours are 8-bit display
    // values in practice, i.e. sRGB.
    srgb_vertex_colours_ = !(ext == ".gltf" || ext == ".glb");
  }

  Model load() {
    const std::string name = file_.string();
    std::error_code ec;
    if (!fs::is_regular_file(file_, ec)) throw io::InputError(name, "", "model file not found");
    Assimp::Importer importer;
    // Only triangles are rendered: points and lines are split off by SortByPType and ignored.
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                           aiProcess_GenSmoothNormals | aiProcess_SortByPType | aiProcess_FlipUVs;
    const aiScene* scene = importer.ReadFile(name, flags);
    if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
      throw io::InputError(name, "", std::string("assimp: ") + importer.GetErrorString());
    scene_ = scene;
    Model model;
    model.file = name;
    for (unsigned i = 0; i < scene->mNumMaterials; ++i)
      model.materials.push_back(material(*scene->mMaterials[i], i));
    if (model.materials.empty()) model.materials.emplace_back();
    walk(*scene->mRootNode, Eigen::Matrix4d::Identity(), &model);
    if (model.triangleCount() == 0) throw io::InputError(name, "", "no triangles in the model");
    return model;
  }

 private:
  Material material(const aiMaterial& m, unsigned index) {
    Material out;
    aiColor4D c;
    if (m.Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) out.diffuse = {c.r, c.g, c.b};
    aiString path;
    bool has = m.GetTexture(aiTextureType_DIFFUSE, 0, &path) == AI_SUCCESS;
    if (!has) has = m.GetTexture(aiTextureType_BASE_COLOR, 0, &path) == AI_SUCCESS;
    if (!has) return out;
    const std::string raw = path.C_Str();
    const std::string where = "material " + std::to_string(index) + " (" + m.GetName().C_Str() + ")";
    if (const aiTexture* emb = scene_->GetEmbeddedTexture(raw.c_str())) {
      out.texture = embedded(*emb, raw);
      if (out.texture < 0)
        warnings_->add(file_.string() + ": " + where + ": embedded texture '" + raw +
                       "' cannot be decoded; using the diffuse colour");
      return out;
    }
    const fs::path resolved = resolveTexturePath(dir_, raw);
    if (resolved.empty()) {
      warnings_->add(file_.string() + ": " + where + ": texture '" + raw +
                     "' not found; using the diffuse colour (" + std::to_string(out.diffuse.x()) +
                     ", " + std::to_string(out.diffuse.y()) + ", " + std::to_string(out.diffuse.z()) +
                     ")");
      return out;
    }
    out.texture = textures_->load(resolved, warnings_);
    return out;
  }

  int embedded(const aiTexture& t, const std::string& raw) {
    const std::string key = file_.string() + "#" + raw;
    cv::Mat img;
    if (t.mHeight == 0) {  // compressed (PNG/JPG bytes), mWidth = byte count
      const cv::Mat bytes(1, static_cast<int>(t.mWidth), CV_8UC1,
                          const_cast<aiTexel*>(t.pcData));
      img = cv::imdecode(bytes, cv::IMREAD_COLOR);
      if (img.empty()) return -1;
      img = toRgb8(img);
    } else {  // raw texels, aiTexel is (b, g, r, a)
      const cv::Mat bgra(static_cast<int>(t.mHeight), static_cast<int>(t.mWidth), CV_8UC4,
                         const_cast<aiTexel*>(t.pcData));
      img = toRgb8(bgra);
    }
    return textures_->add(key, img);
  }

  void walk(const aiNode& node, const Eigen::Matrix4d& T_parent, Model* model) {
    const Eigen::Matrix4d T = T_parent * toEigen(node.mTransformation);
    const Eigen::Matrix3d N = T.topLeftCorner<3, 3>().inverse().transpose();
    for (unsigned k = 0; k < node.mNumMeshes; ++k) {
      const aiMesh& m = *scene_->mMeshes[node.mMeshes[k]];
      if (!(m.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
      MeshPart part;
      part.material = std::min<int>(static_cast<int>(m.mMaterialIndex),
                                    static_cast<int>(model->materials.size()) - 1);
      part.positions.reserve(m.mNumVertices);
      for (unsigned i = 0; i < m.mNumVertices; ++i) {
        const aiVector3D& v = m.mVertices[i];
        part.positions.push_back((T * Eigen::Vector4d(v.x, v.y, v.z, 1.0)).head<3>().cast<float>());
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        if (m.mNormals) n = N * Eigen::Vector3d(m.mNormals[i].x, m.mNormals[i].y, m.mNormals[i].z);
        const double len = n.norm();
        // Zero normals (degenerate faces) are left at zero; the shader then uses the face normal.
        part.normals.push_back(len > 1e-12 && std::isfinite(len)
                                   ? Eigen::Vector3f((n / len).cast<float>())
                                   : Eigen::Vector3f::Zero());
        if (m.mTextureCoords[0])
          part.uvs.emplace_back(m.mTextureCoords[0][i].x, m.mTextureCoords[0][i].y);
        if (m.mColors[0]) {
          const aiColor4D& c = m.mColors[0][i];
          Eigen::Vector3f rgb(c.r, c.g, c.b);
          if (srgb_vertex_colours_)
            for (int j = 0; j < 3; ++j) rgb[j] = srgbToLinear(std::clamp(rgb[j], 0.0f, 1.0f));
          part.colours.push_back(rgb);
        }
      }
      for (unsigned f = 0; f < m.mNumFaces; ++f) {
        const aiFace& face = m.mFaces[f];
        if (face.mNumIndices != 3) continue;
        for (int j = 0; j < 3; ++j) part.indices.push_back(face.mIndices[j]);
      }
      if (!part.indices.empty()) model->parts.push_back(std::move(part));
    }
    for (unsigned c = 0; c < node.mNumChildren; ++c) walk(*node.mChildren[c], T, model);
  }

  fs::path file_;
  fs::path dir_;
  TextureStore* textures_;
  Warnings* warnings_;
  const aiScene* scene_ = nullptr;
  bool srgb_vertex_colours_ = true;
};

}  // namespace

int TextureStore::load(const fs::path& path, Warnings* warnings) {
  const std::string key = fs::weakly_canonical(path).string();
  if (auto it = index_.find(key); it != index_.end()) return it->second;
  if (failed_.count(key)) return -1;
  const cv::Mat img = cv::imread(key, cv::IMREAD_UNCHANGED);
  if (img.empty()) {
    failed_.insert(key);
    if (warnings) warnings->add(key + ": cannot read the texture image; using the diffuse colour");
    return -1;
  }
  return add(key, toRgb8(img));
}

int TextureStore::add(const std::string& key, const cv::Mat& rgb) {
  if (auto it = index_.find(key); it != index_.end()) return it->second;
  images_.push_back(rgb);
  const int i = static_cast<int>(images_.size()) - 1;
  index_[key] = i;
  return i;
}

size_t Model::triangleCount() const {
  size_t n = 0;
  for (const auto& p : parts) n += p.indices.size() / 3;
  return n;
}

fs::path resolveTexturePath(const fs::path& model_dir, const std::string& raw_in) {
  std::string raw = raw_in;
  std::replace(raw.begin(), raw.end(), '\\', '/');
  // MTL lines may carry options ("-bm 1 tex.png") or trailing blanks; assimp keeps only the
  // last token, but be lenient with whitespace anyway.
  while (!raw.empty() && std::isspace(static_cast<unsigned char>(raw.back()))) raw.pop_back();
  while (!raw.empty() && std::isspace(static_cast<unsigned char>(raw.front()))) raw.erase(0, 1);
  if (raw.empty()) return {};
  const fs::path p(raw);
  const fs::path full = p.is_absolute() ? p : model_dir / p;
  std::error_code ec;
  if (fs::is_regular_file(full, ec)) return full;
  if (auto f = findCaseInsensitive(full.parent_path(), p.filename().string()); !f.empty()) return f;
  if (auto f = findCaseInsensitive(model_dir, p.filename().string()); !f.empty()) return f;
  return {};
}

Model loadModel(const fs::path& file, TextureStore* textures, Warnings* warnings) {
  return Loader(file, textures, warnings).load();
}

}  // namespace esvio::render
