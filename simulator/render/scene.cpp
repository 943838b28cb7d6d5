#include "simulator/render/scene.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <stdexcept>

#include "estimator/io/input_error.h"

namespace esvio::render {
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Field-aware YAML access: every error names file and the dotted field path.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw io::InputError(file_, where, what);
  }

  double number(const YAML::Node& n, const std::string& where) const {
    if (!n || !n.IsScalar()) fail(where, "expected a number");
    try {
      const double v = n.as<double>();
      if (!std::isfinite(v)) fail(where, "not finite");
      return v;
    } catch (const YAML::Exception&) {
      fail(where, "not a number: '" + n.Scalar() + "'");
    }
  }

  // A misspelt key (`scal:`, `textrue:`) would otherwise be ignored without a word and the scene
  // silently rendered with the default: reject every key that is not read, at its line.
  void keys(const YAML::Node& map, const std::string& where,
            std::initializer_list<const char*> allowed) const {
    for (const auto& kv : map) {
      const std::string key = kv.first.Scalar();
      bool ok = false;
      for (const char* a : allowed) ok = ok || key == a;
      if (ok) continue;
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      throw io::InputError(file_, std::to_string(kv.first.Mark().line + 1),
                           (where.empty() ? "" : where + ".") + key +
                               ": unknown key (expected " + list + ")");
    }
  }

  std::string string(const YAML::Node& n, const std::string& where) const {
    if (!n || !n.IsScalar()) fail(where, "expected a string");
    return n.Scalar();
  }

  template <int N>
  Eigen::Matrix<double, N, 1> vec(const YAML::Node& n, const std::string& where) const {
    if (!n || !n.IsSequence() || n.size() != N)
      fail(where, "expected " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = number(n[i], where + "[" + std::to_string(i) + "]");
    return v;
  }

  core::Pose pose(const YAML::Node& n, const std::string& where) const {
    if (!n) return {};
    if (!n.IsMap()) fail(where, "expected a map with p and q_wxyz or rpy_deg");
    keys(n, where, {"p", "q_wxyz", "rpy_deg"});
    const Eigen::Vector3d p = n["p"] ? vec<3>(n["p"], where + ".p") : Eigen::Vector3d::Zero();
    if (n["q_wxyz"] && n["rpy_deg"]) fail(where, "give q_wxyz or rpy_deg, not both");
    if (n["q_wxyz"]) {
      const Eigen::Vector4d q = vec<4>(n["q_wxyz"], where + ".q_wxyz");
      if (q.norm() < 1e-9) fail(where + ".q_wxyz", "zero quaternion");
      return core::Pose(core::Quat(q[0], q[1], q[2], q[3]), p);
    }
    if (n["rpy_deg"]) {
      const Eigen::Vector3d rpy = vec<3>(n["rpy_deg"], where + ".rpy_deg") * (kPi / 180.0);
      const core::Quat q = Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX());
      return core::Pose(q, p);
    }
    return core::Pose(core::Quat::Identity(), p);
  }

 private:
  std::string file_;
};

}  // namespace

std::string Lighting::validate() const {
  if (!(ambient >= 0.0)) return "lighting.ambient: must be >= 0";
  if (!(directional >= 0.0)) return "lighting.directional: must be >= 0";
  if (!(direction_inW.allFinite() && std::abs(direction_inW.norm() - 1.0) < 1e-6))
    return "lighting.direction_inW: must be a unit vector";
  return {};
}

SceneObject& Scene::addModel(const fs::path& file, const core::Pose& T_MtoW,
                             const Eigen::Vector3d& scale, const fs::path& texture_override) {
  SceneObject obj;
  obj.model = loadModel(file, &textures, &warnings);
  obj.T_MtoW = T_MtoW;
  obj.scale = scale;
  if (!texture_override.empty()) {
    const int tex = textures.load(texture_override, &warnings);
    for (auto& m : obj.model.materials) {
      m.texture = tex;
      // The override is the whole appearance: do not tint it by the file's own colours.
      if (tex >= 0) m.diffuse = Eigen::Vector3f::Ones();
    }
  }
  objects.push_back(std::move(obj));
  return objects.back();
}

Scene Scene::load(const fs::path& yaml_file) {
  const std::string file = yaml_file.string();
  const Reader r(file);
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw io::InputError(file, "", "cannot open the scene file");
  } catch (const YAML::Exception& e) {
    throw io::InputError(file, "line " + std::to_string(e.mark.line + 1), e.msg);
  }
  if (!root.IsMap()) r.fail("", "expected a YAML map at the top level");
  r.keys(root, "", {"name", "background", "lighting", "meshes", "views"});
  const fs::path dir = yaml_file.parent_path();
  Scene s;
  s.name = root["name"] ? r.string(root["name"], "name") : yaml_file.stem().string();
  if (root["background"]) {
    s.background = r.number(root["background"], "background");
    if (s.background < 0.0 || s.background > 1.0) r.fail("background", "must be in [0, 1]");
  }
  if (const YAML::Node l = root["lighting"]) {
    if (!l.IsMap()) r.fail("lighting", "expected a map");
    r.keys(l, "lighting", {"ambient", "directional", "direction_inW"});
    if (l["ambient"]) s.lighting.ambient = r.number(l["ambient"], "lighting.ambient");
    if (l["directional"]) s.lighting.directional = r.number(l["directional"], "lighting.directional");
    if (l["direction_inW"]) {
      const Eigen::Vector3d d = r.vec<3>(l["direction_inW"], "lighting.direction_inW");
      if (d.norm() < 1e-9) r.fail("lighting.direction_inW", "zero vector");
      s.lighting.direction_inW = d.normalized();
    }
    if (const std::string e = s.lighting.validate(); !e.empty()) r.fail("", e);
  }
  const YAML::Node meshes = root["meshes"];
  if (!meshes || !meshes.IsSequence() || meshes.size() == 0)
    r.fail("meshes", "expected a non-empty list of meshes");
  for (size_t i = 0; i < meshes.size(); ++i) {
    const std::string w = "meshes[" + std::to_string(i) + "]";
    const YAML::Node m = meshes[i];
    if (!m.IsMap()) r.fail(w, "expected a map");
    r.keys(m, w, {"file", "T_MtoW", "scale", "texture"});
    const fs::path model = dir / r.string(m["file"], w + ".file");
    const core::Pose T_MtoW = r.pose(m["T_MtoW"], w + ".T_MtoW");
    Eigen::Vector3d scale = Eigen::Vector3d::Ones();
    if (const YAML::Node sc = m["scale"]) {
      scale = sc.IsSequence() ? r.vec<3>(sc, w + ".scale")
                              : Eigen::Vector3d::Constant(r.number(sc, w + ".scale"));
      if (!(scale.array() > 0.0).all()) r.fail(w + ".scale", "must be > 0");
    }
    fs::path tex;
    if (m["texture"]) tex = dir / r.string(m["texture"], w + ".texture");
    if (!tex.empty() && !fs::exists(tex)) {
      s.warnings.add(file + ":" + w + ".texture: '" + tex.string() +
                     "' not found; keeping the model's own materials");
      tex.clear();
    }
    try {
      s.addModel(model, T_MtoW, scale, tex);
    } catch (const io::InputError& e) {
      r.fail(w + ".file", e.what());
    }
  }
  if (const YAML::Node views = root["views"]) {
    if (!views.IsSequence()) r.fail("views", "expected a list");
    for (size_t i = 0; i < views.size(); ++i) {
      const std::string w = "views[" + std::to_string(i) + "]";
      const YAML::Node v = views[i];
      if (!v.IsMap()) r.fail(w, "expected a map");
      r.keys(v, w, {"name", "T_CtoW", "p_CinW", "look_at_W"});
      SceneView view;
      view.name = r.string(v["name"], w + ".name");
      if (v["T_CtoW"]) {
        view.T_CtoW = r.pose(v["T_CtoW"], w + ".T_CtoW");
      } else {
        const Eigen::Vector3d p = r.vec<3>(v["p_CinW"], w + ".p_CinW");
        const Eigen::Vector3d t = r.vec<3>(v["look_at_W"], w + ".look_at_W");
        try {
          view.T_CtoW = lookAt(p, t);
        } catch (const std::invalid_argument& e) {
          r.fail(w, e.what());
        }
      }
      s.views.push_back(view);
    }
  }
  return s;
}

const SceneView* Scene::findView(const std::string& view_name) const {
  for (const auto& v : views)
    if (v.name == view_name) return &v;
  return nullptr;
}

size_t Scene::triangleCount() const {
  size_t n = 0;
  for (const auto& o : objects) n += o.model.triangleCount();
  return n;
}

core::Pose lookAt(const Eigen::Vector3d& p_CinW, const Eigen::Vector3d& target_inW,
                  const Eigen::Vector3d& up_inW) {
  const Eigen::Vector3d z = target_inW - p_CinW;
  if (z.norm() < 1e-12) throw std::invalid_argument("lookAt: target equals the camera position");
  const Eigen::Vector3d zc = z.normalized();
  const Eigen::Vector3d xc_raw = zc.cross(up_inW);  // right = forward x up
  if (xc_raw.norm() < 1e-6 * up_inW.norm())
    throw std::invalid_argument("lookAt: viewing direction parallel to up");
  const Eigen::Vector3d xc = xc_raw.normalized();
  const Eigen::Vector3d yc = zc.cross(xc);  // down
  Eigen::Matrix3d R_CtoW;
  R_CtoW.col(0) = xc;
  R_CtoW.col(1) = yc;
  R_CtoW.col(2) = zc;
  return core::Pose(R_CtoW, p_CinW);
}

}  // namespace esvio::render
