#include "estimator/pipeline/options_table.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <set>

#include "estimator/io/text_parse.h"
#include "estimator/io/yaml_strict.h"
#include "estimator/pipeline/aggregate_fields.h"

namespace esvio::pipeline {

namespace {

// ---------------------------------------------------------------------------------------------
// Scalar types: text -> field (with the error) and field -> text.
// ---------------------------------------------------------------------------------------------

std::string parseNumber(const std::string& s, double* v) {
  double x = 0.0;
  switch (io::yaml::parseNumber(s, &x)) {
    case io::yaml::NumberText::kNumber:
      *v = x;  // ranges are validate()'s job, which names the field
      return "";
    case io::yaml::NumberText::kNotFinite:
      return "expected a finite number, got '" + s + "'";
    case io::yaml::NumberText::kNotANumber:
      break;
  }
  return "expected a number, got '" + s + "'";
}

std::string parseInteger(const std::string& s, int* v) {
  int64_t x = 0;
  if (!io::parseInt64(s, &x) || x < INT_MIN || x > INT_MAX)
    return "expected an integer, got '" + s + "'";
  *v = static_cast<int>(x);
  return "";
}

std::string parseFlag(const std::string& s, bool* v) {
  return io::yaml::parseBool(s, v) ? "" : "expected true or false, got '" + s + "'";
}

// Enums: the module's own names where it has them, else here.
bool parseFrameMode(const std::string& s, frontend::FrameMode* m) {
  if (s == "fixed_rate")
    *m = frontend::FrameMode::kFixedRate;
  else if (s == "event_count")
    *m = frontend::FrameMode::kEventCount;
  else
    return false;
  return true;
}
std::string printFrameMode(frontend::FrameMode m) {
  return m == frontend::FrameMode::kFixedRate ? "fixed_rate" : "event_count";
}
bool parseMsckfInitMode(const std::string& s, msckf::InitMode* m) {
  if (s == "auto")
    *m = msckf::InitMode::kAuto;
  else if (s == "static")
    *m = msckf::InitMode::kStatic;
  else if (s == "dynamic")
    *m = msckf::InitMode::kDynamic;
  else
    return false;
  return true;
}
std::string printMsckfInitMode(msckf::InitMode m) { return msckf::toString(m); }
std::string printFeatures(FeatureSource s) { return toString(s); }
std::string printInit(InitMode m) { return toString(m); }
bool parseCompression(const std::string& s, msckf::Compression* c) {
  if (s == "information")
    *c = msckf::Compression::kInformation;
  else if (s == "qr")
    *c = msckf::Compression::kQr;
  else
    return false;
  return true;
}
std::string printCompression(msckf::Compression c) {
  return c == msckf::Compression::kInformation ? "information" : "qr";
}
bool parseSelection(const std::string& s, voxelmap::SelectionMode* m) {
  return msckf::parseSelectionMode(s, m);
}
std::string printSelection(voxelmap::SelectionMode m) { return msckf::toString(m); }
bool parseFullVoxel(const std::string& s, voxelmap::FullVoxelPolicy* p) {
  if (s == "reject")
    *p = voxelmap::FullVoxelPolicy::kReject;
  else if (s == "replace_weaker")
    *p = voxelmap::FullVoxelPolicy::kReplaceWeaker;
  else
    return false;
  return true;
}
std::string printFullVoxel(voxelmap::FullVoxelPolicy p) {
  return p == voxelmap::FullVoxelPolicy::kReject ? "reject" : "replace_weaker";
}

// ---------------------------------------------------------------------------------------------
// The builder: one Scope per Options struct of the tree.
// ---------------------------------------------------------------------------------------------

struct Table {
  std::vector<OptionSpec> specs;  // sorted by key once built
  std::vector<OptionStructCoverage> coverage;
  std::vector<std::pair<std::string, std::string>> exclusions;
};

template <class S>
class Scope {
 public:
  using At = std::function<S*(PipelineOptions*, RunnerOptions*)>;
  using ConstAt = std::function<const S*(const PipelineOptions&, const RunnerOptions&)>;

  Scope(Table* t, std::string prefix, std::string name, std::string header, bool runner, At at,
        ConstAt cat)
      : t_(t),
        prefix_(std::move(prefix)),
        name_(std::move(name)),
        owner_(name_ + " (" + header + ")"),
        runner_(runner),
        at_(std::move(at)),
        cat_(std::move(cat)) {}
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;

  // The coverage record is written when the scope's declarations end.
  ~Scope() {
    t_->coverage.push_back(
        {name_, prefix_, aggregateFieldCount<S>(), offsets_.size(), duplicates_});
  }

  void number(const char* key, double S::*m) {
    add(key, m, OptionType::kNumber, "a number", &parseNumber,
        [](const double& v) { return io::formatDouble(v); });
  }
  void integer(const char* key, int S::*m) {
    add(key, m, OptionType::kInteger, "an integer", &parseInteger,
        [](const int& v) { return std::to_string(v); });
  }
  void flag(const char* key, bool S::*m) {
    add(key, m, OptionType::kBool, "true or false", &parseFlag,
        [](const bool& v) { return std::string(v ? "true" : "false"); });
  }
  template <class E>
  void choice(const char* key, E S::*m, const char* expected, bool (*parse)(const std::string&, E*),
              std::string (*print)(E)) {
    const std::string exp = expected;
    add(
        key, m, OptionType::kChoice, exp,
        [parse, exp](const std::string& s, E* v) {
          return parse(s, v) ? std::string() : "expected " + exp + ", got '" + s + "'";
        },
        [print](const E& v) { return print(v); });
  }

  /// A nested Options struct: its keys are key.*.
  template <class C>
  Scope<C> nest(const char* key, C S::*m, const char* name, const char* header) {
    declare(m);
    At at = at_;
    ConstAt cat = cat_;
    return Scope<C>(
        t_, path(key), name, header, runner_,
        [at, m](PipelineOptions* o, RunnerOptions* r) { return &(at(o, r)->*m); },
        [cat, m](const PipelineOptions& o, const RunnerOptions& r) { return &(cat(o, r)->*m); });
  }

  /// A nested struct whose fields are keys of this scope, without a key level of its own: the
  /// initialisers' msckf::PriorStds keep the keys they had as flat fields
  /// (msckf.initializer.sigma_tilt, msckf.initializer.dynamic.sigma_tilt).
  template <class C>
  Scope<C> inlined(C S::*m, const char* name, const char* header) {
    declare(m);
    At at = at_;
    ConstAt cat = cat_;
    return Scope<C>(
        t_, prefix_, name, header, runner_,
        [at, m](PipelineOptions* o, RunnerOptions* r) { return &(at(o, r)->*m); },
        [cat, m](const PipelineOptions& o, const RunnerOptions& r) { return &(cat(o, r)->*m); });
  }

  /// A field that is deliberately not a key.
  template <class F>
  void exclude(const char* key, F S::*m, const char* why) {
    declare(m);
    t_->exclusions.emplace_back(path(key), why);
  }

 private:
  std::string path(const char* key) const { return io::yaml::joinPath(prefix_, key); }

  // Fields are told apart by their offset in a default-constructed S.
  template <class F>
  void declare(F S::*m) {
    static const S probe{};
    const auto off =
        reinterpret_cast<const char*>(&(probe.*m)) - reinterpret_cast<const char*>(&probe);
    if (!offsets_.insert(off).second) ++duplicates_;
  }

  template <class F, class Parse, class Print>
  void add(const char* key, F S::*m, OptionType type, std::string expected, Parse parse,
           Print print) {
    declare(m);
    At at = at_;
    ConstAt cat = cat_;
    OptionSpec spec;
    spec.key = path(key);
    spec.type = type;
    spec.expected = std::move(expected);
    spec.owner = owner_;
    spec.runner = runner_;
    spec.set = [at, m, parse](PipelineOptions* o, RunnerOptions* r, const std::string& text) {
      F v{};
      std::string e = parse(text, &v);
      if (e.empty()) at(o, r)->*m = v;
      return e;
    };
    spec.get = [cat, m, print](const PipelineOptions& o, const RunnerOptions& r) {
      return print(cat(o, r)->*m);
    };
    t_->specs.push_back(std::move(spec));
  }

  Table* t_;
  std::string prefix_, name_, owner_;
  bool runner_;
  At at_;
  ConstAt cat_;
  std::set<std::ptrdiff_t> offsets_;
  std::size_t duplicates_ = 0;
};

// ---------------------------------------------------------------------------------------------
// The declarations. Keys are the field names; nested structs are nested maps.
// ---------------------------------------------------------------------------------------------

void declareFrontend(Scope<frontend::EventFrontendOptions>& f) {
  using F = frontend::EventFrontendOptions;
  f.choice("mode", &F::mode, "fixed_rate or event_count", &parseFrameMode, &printFrameMode);
  f.number("frame_rate", &F::frame_rate);
  f.integer("events_per_frame", &F::events_per_frame);
  f.number("max_frame_rate", &F::max_frame_rate);
  f.flag("gyro_prediction", &F::gyro_prediction);
  f.number("latency", &F::latency);
  f.integer("threads", &F::threads);
  {
    using T = frontend::TimeSurfaceOptions;
    auto s = f.nest("time_surface", &F::time_surface, "TimeSurfaceOptions",
                    "estimator/frontend/time_surface.h");
    s.number("eta", &T::eta);
    s.flag("polarity", &T::polarity);
  }
  using T = frontend::StereoTrackerOptions;
  auto t =
      f.nest("tracker", &F::tracker, "StereoTrackerOptions", "estimator/frontend/stereo_tracker.h");
  t.flag("undistort", &T::undistort);
  t.integer("smoothing_kernel", &T::smoothing_kernel);
  t.integer("max_features", &T::max_features);
  t.number("min_distance", &T::min_distance);
  t.number("quality_level", &T::quality_level);
  t.integer("block_size", &T::block_size);
  t.integer("border", &T::border);
  t.number("duplicate_distance", &T::duplicate_distance);
  t.integer("klt_window", &T::klt_window);
  t.integer("klt_levels", &T::klt_levels);
  t.integer("klt_iterations", &T::klt_iterations);
  t.number("klt_epsilon", &T::klt_epsilon);
  t.number("fb_threshold", &T::fb_threshold);
  t.number("klt_error_ratio", &T::klt_error_ratio);
  t.number("anchor_refine_radius", &T::anchor_refine_radius);
  t.number("anchor_error_ratio", &T::anchor_error_ratio);
  t.flag("temporal_ransac", &T::temporal_ransac);
  t.number("ransac_threshold", &T::ransac_threshold);
  t.number("ransac_confidence", &T::ransac_confidence);
  t.flag("stereo", &T::stereo);
  t.number("stereo_fb_threshold", &T::stereo_fb_threshold);
  t.number("stereo_error_ratio", &T::stereo_error_ratio);
  t.number("stereo_epipolar_threshold", &T::stereo_epipolar_threshold);
  t.number("stereo_min_depth", &T::stereo_min_depth);
  t.number("stereo_max_depth", &T::stereo_max_depth);
  t.number("stereo_depth_change", &T::stereo_depth_change);
  t.number("stereo_init_depth", &T::stereo_init_depth);
}

void declareMapPoints(Scope<msckf::MapPointOptions>& mp) {
  using M = msckf::MapPointOptions;
  mp.flag("enabled", &M::enabled);
  mp.integer("max_in_state", &M::max_in_state);
  mp.integer("max_gate_failures", &M::max_gate_failures);
  mp.integer("max_dormant", &M::max_dormant);
  mp.number("max_dormant_time", &M::max_dormant_time);
  mp.flag("keep_history", &M::keep_history);
  {
    auto v = mp.nest("map", &M::map, "VoxelMapOptions", "estimator/voxelmap/voxel_map.h");
    v.number("voxel_size", &voxelmap::VoxelMapOptions::voxel_size);
  }
  {
    using S = voxelmap::SelectionOptions;
    auto s = mp.nest("selection", &M::selection, "SelectionOptions",
                     "estimator/voxelmap/point_selector.h");
    s.choice("mode", &S::mode, "voxel or sequential", &parseSelection, &printSelection);
    s.integer("budget", &S::budget);
    s.integer("neighbourhood", &S::neighbourhood);
    s.flag("frustum", &S::frustum);
  }
  using G = voxelmap::ManagementOptions;
  auto g = mp.nest("management", &M::management, "ManagementOptions",
                   "estimator/voxelmap/point_manager.h");
  g.flag("enabled", &G::enabled);
  g.flag("temporal_consistency", &G::temporal_consistency);
  g.integer("min_observations", &G::min_observations);
  g.flag("proximity_culling", &G::proximity_culling);
  g.number("min_distance", &G::min_distance);
  g.flag("capacity_limit", &G::capacity_limit);
  g.integer("capacity", &G::capacity);
  g.choice("full_voxel", &G::full_voxel, "reject or replace_weaker", &parseFullVoxel,
           &printFullVoxel);
}

void declarePriorStds(Scope<msckf::PriorStds>& p) {
  using P = msckf::PriorStds;
  p.number("sigma_tilt", &P::sigma_tilt);
  p.number("sigma_yaw", &P::sigma_yaw);
  p.number("sigma_position", &P::sigma_position);
  p.number("sigma_velocity", &P::sigma_velocity);
  p.number("sigma_bg", &P::sigma_bg);
  p.number("sigma_ba", &P::sigma_ba);
}

void declareInitializer(Scope<msckf::InitializerOptions>& in) {
  using I = msckf::InitializerOptions;
  in.choice("mode", &I::mode, "auto, static or dynamic", &parseMsckfInitMode, &printMsckfInitMode);
  in.number("window", &I::window);
  in.number("max_accel_std", &I::max_accel_std);
  in.number("max_gyro_std", &I::max_gyro_std);
  in.number("max_rest_disparity_px", &I::max_rest_disparity_px);
  in.integer("min_rest_disparity_features", &I::min_rest_disparity_features);
  {
    auto p = in.inlined(&I::prior, "PriorStds", "estimator/msckf/prior_stds.h");
    declarePriorStds(p);
  }
  using D = msckf::DynamicInitializerOptions;
  auto d = in.nest("dynamic", &I::dynamic, "DynamicInitializerOptions",
                   "estimator/msckf/dynamic_initializer.h");
  d.number("window", &D::window);
  d.number("min_span", &D::min_span);
  d.integer("min_frames", &D::min_frames);
  d.integer("max_frames", &D::max_frames);
  d.integer("min_stereo_features", &D::min_stereo_features);
  d.integer("min_pose_inliers", &D::min_pose_inliers);
  d.number("min_depth", &D::min_depth);
  d.number("max_depth", &D::max_depth);
  d.number("max_stereo_px", &D::max_stereo_px);
  d.number("inlier_px", &D::inlier_px);
  d.number("huber_px", &D::huber_px);
  d.integer("ransac_iterations", &D::ransac_iterations);
  d.integer("refine_rounds", &D::refine_rounds);
  d.integer("ba_iterations", &D::ba_iterations);
  d.flag("gyro_in_ba", &D::gyro_in_ba);
  d.number("sigma_gyro_floor", &D::sigma_gyro_floor);
  d.number("min_translation", &D::min_translation);
  d.number("min_rotation", &D::min_rotation);
  d.number("max_reproj_rms_px", &D::max_reproj_rms_px);
  d.number("max_rotation_residual", &D::max_rotation_residual);
  d.number("max_gravity_error", &D::max_gravity_error);
  d.number("sigma_vision_position", &D::sigma_vision_position);
  d.number("max_imu_extrapolation", &D::max_imu_extrapolation);
  {
    auto p = d.inlined(&D::prior, "PriorStds", "estimator/msckf/prior_stds.h");
    declarePriorStds(p);
  }
  d.flag("estimate_ba", &D::estimate_ba);
}

void declareMsckf(Scope<msckf::MsckfOptions>& m) {
  using M = msckf::MsckfOptions;
  m.integer("max_clones", &M::max_clones);
  m.number("sigma_ext_rot", &M::sigma_ext_rot);
  m.number("sigma_ext_pos", &M::sigma_ext_pos);
  m.number("sigma_focal_center", &M::sigma_focal_center);
  m.number("sigma_distortion", &M::sigma_distortion);
  m.number("sigma_time_offset", &M::sigma_time_offset);
  {
    using S = msckf::StateOptions;
    auto s = m.nest("state", &M::state, "StateOptions", "estimator/msckf/state.h");
    s.flag("calib_extrinsics", &S::calib_extrinsics);
    s.flag("calib_intrinsics", &S::calib_intrinsics);
    s.flag("calib_time_offset", &S::calib_time_offset);
    s.flag("fej", &S::fej);
  }
  {
    using P = msckf::PropagatorOptions;
    auto p =
        m.nest("propagator", &M::propagator, "PropagatorOptions", "estimator/msckf/propagator.h");
    p.exclude("noise", &P::noise, "the Msckf takes the IMU noise from the rig's calib.yaml");
    p.number("max_extrapolation", &P::max_extrapolation);
    p.number("buffer_keep", &P::buffer_keep);
    p.number("max_gap", &P::max_gap);
  }
  {
    using U = msckf::UpdaterOptions;
    auto u = m.nest("updater", &M::updater, "UpdaterOptions", "estimator/msckf/updater_msckf.h");
    u.choice("compression", &U::compression, "information or qr", &parseCompression,
             &printCompression);
    u.number("pixel_sigma", &U::pixel_sigma);
    u.number("chi2_probability", &U::chi2_probability);
    u.number("chi2_multiplier", &U::chi2_multiplier);
    u.integer("max_features", &U::max_features);
    u.integer("min_clones", &U::min_clones);
    u.integer("threads", &U::threads);
    using T = msckf::TriangulatorOptions;
    auto t = u.nest("triangulator", &U::triangulator, "TriangulatorOptions",
                    "estimator/msckf/triangulator.h");
    t.number("min_depth", &T::min_depth);
    t.number("max_depth", &T::max_depth);
    t.number("max_condition", &T::max_condition);
    t.number("max_reproj_px", &T::max_reproj_px);
    t.number("min_parallax_rad", &T::min_parallax_rad);
    t.integer("max_iterations", &T::max_iterations);
  }
  {
    using K = msckf::KeyframeOptions;
    auto k =
        m.nest("keyframe", &M::keyframe, "KeyframeOptions", "estimator/msckf/keyframe_policy.h");
    k.number("min_parallax_px", &K::min_parallax_px);
    k.integer("min_shared_features", &K::min_shared_features);
  }
  {
    auto in = m.nest("initializer", &M::initializer, "InitializerOptions",
                     "estimator/msckf/initializer.h");
    declareInitializer(in);
  }
  {
    auto mp = m.nest("map_points", &M::map_points, "MapPointOptions",
                     "estimator/msckf/updater_map_points.h");
    declareMapPoints(mp);
  }
  using F = msckf::FaultOptions;
  auto f = m.nest("faults", &M::faults, "FaultOptions", "estimator/msckf/fault_monitor.h");
  f.number("max_featureless_time", &F::max_featureless_time);
  f.number("max_speed", &F::max_speed);
  f.number("max_angular_rate", &F::max_angular_rate);
  f.number("position_slack", &F::position_slack);
  f.number("rotation_slack", &F::rotation_slack);
}

Table build() {
  Table t;
  {
    using P = PipelineOptions;
    Scope<P> p(
        &t, "", "PipelineOptions", "estimator/pipeline/pipeline_options.h", false,
        [](PipelineOptions* o, RunnerOptions*) { return o; },
        [](const PipelineOptions& o, const RunnerOptions&) { return &o; });
    p.choice("features", &P::features, "events or gt", &parseFeatureSource, &printFeatures);
    p.choice("init", &P::init, "auto or groundtruth", &parseInitMode, &printInit);
    p.number("output_rate", &P::output_rate);
    p.number("imu_margin", &P::imu_margin);
    p.number("max_events_per_pixel", &P::max_events_per_pixel);
    p.number("dark_camera_ratio", &P::dark_camera_ratio);
    {
      using G = GroundTruthInitOptions;
      auto g = p.nest("groundtruth_init", &P::groundtruth_init, "GroundTruthInitOptions",
                      "estimator/pipeline/pipeline_options.h");
      g.number("sigma_theta", &G::sigma_theta);
      g.number("sigma_position", &G::sigma_position);
      g.number("sigma_velocity", &G::sigma_velocity);
      g.number("sigma_bg", &G::sigma_bg);
      g.number("sigma_ba", &G::sigma_ba);
      g.number("velocity_half_window", &G::velocity_half_window);
    }
    {
      auto f = p.nest("frontend", &P::frontend, "EventFrontendOptions",
                      "estimator/frontend/event_frontend.h");
      declareFrontend(f);
    }
    auto m = p.nest("msckf", &P::msckf, "MsckfOptions", "estimator/msckf/msckf.h");
    declareMsckf(m);
  }
  {
    using R = RunnerOptions;
    Scope<R> r(
        &t, "runner", "RunnerOptions", "estimator/pipeline/pipeline_options.h", true,
        [](PipelineOptions*, RunnerOptions* r) { return r; },
        [](const PipelineOptions&, const RunnerOptions& r) { return &r; });
    r.number("event_window", &R::event_window);
    r.number("imu_lookahead", &R::imu_lookahead);
    r.number("max_duration", &R::max_duration);
  }
  std::sort(t.specs.begin(), t.specs.end(),
            [](const OptionSpec& a, const OptionSpec& b) { return a.key < b.key; });
  return t;
}

const Table& table() {
  static const Table t = build();
  return t;
}

}  // namespace

const std::vector<OptionSpec>& optionTable() { return table().specs; }

const OptionSpec* findOption(const std::string& key) {
  const auto& s = optionTable();
  const auto it = std::lower_bound(
      s.begin(), s.end(), key, [](const OptionSpec& a, const std::string& k) { return a.key < k; });
  return it != s.end() && it->key == key ? &*it : nullptr;
}

bool isOptionGroup(const std::string& prefix) {
  const std::string p = prefix + ".";
  const auto& s = optionTable();
  const auto it = std::lower_bound(
      s.begin(), s.end(), p, [](const OptionSpec& a, const std::string& k) { return a.key < k; });
  return it != s.end() && it->key.compare(0, p.size(), p) == 0;
}

std::string setOption(const std::string& key, const std::string& text, PipelineOptions* o,
                      RunnerOptions* r) {
  const OptionSpec* spec = findOption(key);
  if (!spec || (spec->runner && !r)) return "unknown key";
  return spec->set(o, r, text);
}

const std::vector<OptionStructCoverage>& optionCoverage() { return table().coverage; }

const std::vector<std::pair<std::string, std::string>>& optionExclusions() {
  return table().exclusions;
}

std::string optionsMarkdown() {
  const PipelineOptions o;
  const RunnerOptions r;
  std::string s = "| key | type | default | documented in |\n|---|---|---|---|\n";
  for (const OptionSpec& spec : optionTable())
    s += "| `" + spec.key + "` | " + spec.expected + " | `" + spec.get(o, r) + "` | " + spec.owner +
         " |\n";
  for (const auto& [key, why] : optionExclusions())
    s += "| (`" + key + "`) | not a key: " + why + " | | |\n";
  return s;
}

}  // namespace esvio::pipeline
