#include "tools/esvio_sweep/sweep_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"
#include "estimator/pipeline/pipeline_config.h"
#include "simulator/events/event_generator.h"
#include "simulator/events/noise_model.h"
#include "simulator/sim/rig_presets.h"

namespace fs = std::filesystem;

namespace esvio::tools::sweep {

std::string TrajectorySpec::name() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s-t%llu-%gs", motion.c_str(),
                static_cast<unsigned long long>(seed), duration);
  return buf;
}

std::string NoiseLevel::yaml() const {
  std::string events, noise;
  for (const auto& [key, v] : values) {
    const std::string line =
        "  " + key.substr(key.find('.') + 1) + ": " + io::formatDouble(v) + "\n";
    (key.rfind("events.", 0) == 0 ? events : noise) += line;
  }
  std::string out = "preset: " + preset + "\n";
  if (!events.empty()) out += "events:\n" + events;
  if (!noise.empty()) out += "noise:\n" + noise;
  return out;
}

namespace {

// The explicit noise keys of a noise level -> esvio_sim's noise-YAML key.
const std::vector<std::pair<std::string, std::string>>& noiseKeys() {
  static const std::vector<std::pair<std::string, std::string>> k = {
      {"background_rate_hz", "noise.shot_rate_hz"},
      {"shot_dark_gain", "noise.shot_dark_gain"},
      {"leak_rate_hz", "noise.leak_rate_hz"},
      {"hot_pixel_fraction", "noise.hot_pixel_fraction"},
      {"hot_pixel_rate_hz", "noise.hot_pixel_rate_hz"},
      {"jitter_s", "noise.timestamp_jitter"},
      {"drop_probability", "noise.drop_probability"},
      {"threshold_mismatch", "events.threshold_mismatch"},
      {"threshold_noise", "events.threshold_noise"},
      {"refractory_period_s", "events.refractory_period"},
      {"lowpass_cutoff_hz", "events.lowpass_cutoff_hz"}};
  return k;
}

std::string lineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? " (line " + std::to_string(m.line + 1) + ")" : "";
}

bool validName(const std::string& s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(),
                     [](char c) {
                       return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' ||
                              c == '.';
                     }) &&
         s != "." && s != "..";
}

// Strict reading of the YAML tree: every error names the file, the key path and the line.
class Reader {
 public:
  Reader(std::string file, std::string base_dir)
      : file_(std::move(file)), base_(std::move(base_dir)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what,
                         const YAML::Node& at) const {
    throw io::InputError(file_, path, what + lineOf(at));
  }

  // The keys of a map, checked against the allowed ones and for repeats; returns key -> node.
  std::map<std::string, YAML::Node> map(const YAML::Node& n, const std::string& path,
                                        const std::vector<std::string>& allowed) const {
    if (!n.IsMap()) fail(path.empty() ? "(top level)" : path, "expected a map", n);
    std::map<std::string, YAML::Node> out;
    std::map<std::string, int> first_line;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(path, "a key must be a plain name", kv.first);
      const std::string key = kv.first.Scalar();
      const std::string full = path.empty() ? key : path + "." + key;
      const int line = kv.first.Mark().line + 1;
      if (const auto [it, fresh] = first_line.emplace(key, line); !fresh)
        fail(full, "duplicate key (first at line " + std::to_string(it->second) + ")", kv.first);
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(full, "unknown key (expected one of: " + list + ")", kv.first);
      }
      out.emplace(key, kv.second);
    }
    return out;
  }

  std::string scalar(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(path, "expected a single value", n);
    return n.Scalar();
  }
  std::string name(const YAML::Node& n, const std::string& path) const {
    const std::string s = scalar(n, path);
    if (!validName(s)) fail(path, "'" + s + "' is not a name (letters, digits, '_', '-', '.')", n);
    return s;
  }
  double number(const YAML::Node& n, const std::string& path) const {
    double v = 0.0;
    if (!io::parseDouble(scalar(n, path), &v) || !std::isfinite(v))
      fail(path, "expected a finite number, got '" + n.Scalar() + "'", n);
    return v;
  }
  int64_t integer(const YAML::Node& n, const std::string& path) const {
    int64_t v = 0;
    if (!io::parseInt64(scalar(n, path), &v))
      fail(path, "expected an integer, got '" + n.Scalar() + "'", n);
    return v;
  }
  std::vector<YAML::Node> list(const YAML::Node& n, const std::string& path) const {
    if (!n.IsSequence()) fail(path, "expected a list", n);
    std::vector<YAML::Node> out;
    for (const auto& e : n) out.push_back(e);
    if (out.empty()) fail(path, "expected at least one entry", n);
    return out;
  }
  // A path relative to the sweep file's folder, made absolute; it must exist.
  std::string file(const YAML::Node& n, const std::string& path) const {
    const std::string s = scalar(n, path);
    fs::path p(s);
    if (p.is_relative()) p = fs::path(base_) / p;
    p = p.lexically_normal();
    if (!fs::is_regular_file(p)) fail(path, "no such file '" + p.string() + "'", n);
    return fs::absolute(p).lexically_normal().string();
  }
  // scenes/<name>.yaml in the sweep file's folder or one above it, else in the working folder.
  std::string sceneByName(const std::string& name, const YAML::Node& n,
                          const std::string& path) const {
    std::vector<fs::path> tried;
    for (fs::path d = fs::absolute(base_);; d = d.parent_path()) {
      tried.push_back(d / "scenes" / (name + ".yaml"));
      if (fs::is_regular_file(tried.back())) return tried.back().lexically_normal().string();
      if (d == d.parent_path()) break;
    }
    const fs::path cwd = fs::absolute(fs::path("scenes") / (name + ".yaml"));
    if (fs::is_regular_file(cwd)) return cwd.lexically_normal().string();
    fail(path,
         "no scene '" + name + "': scenes/" + name +
             ".yaml is in neither the sweep file's folder, one above it, nor the working "
             "folder (or give {name: ..., file: ...})",
         n);
  }

  // An esvio_run config block: nested maps or dotted keys -> (dotted key, value), each key
  // checked against esvio_run's table and its value against the key's type.
  void config(const YAML::Node& n, const std::string& path, ConfigOverrides* out) const {
    if (!n.IsMap()) fail(path, "expected a map of esvio_run config keys", n);
    flatten(n, path, "", out);
  }

 private:
  void flatten(const YAML::Node& n, const std::string& path, const std::string& prefix,
               ConfigOverrides* out) const {
    std::set<std::string> seen;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(path, "a key must be a plain name", kv.first);
      const std::string key = prefix + kv.first.Scalar();
      if (!seen.insert(key).second) fail(path + "." + key, "duplicate key", kv.first);
      if (kv.second.IsMap()) {
        flatten(kv.second, path, key + ".", out);
        continue;
      }
      const std::string value = scalar(kv.second, path + "." + key);
      checkConfigKey(key, value, path + "." + key, kv.first);
      out->emplace_back(key, value);
    }
  }

  void checkConfigKey(const std::string& key, const std::string& value, const std::string& path,
                      const YAML::Node& at) const {
    static const std::vector<std::pair<std::string, std::string>> keys =
        pipeline::configValues(pipeline::PipelineOptions{}, pipeline::RunnerOptions{});
    const bool known =
        std::any_of(keys.begin(), keys.end(), [&](const auto& kv) { return kv.first == key; });
    if (!known)
      fail(path, "unknown esvio_run config key (estimator/pipeline/pipeline_config.h)", at);
    // The value's type, as esvio_run will read it: apply it alone to default options.
    std::string nested, indent;
    std::size_t start = 0;
    for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1) {
      nested += indent + key.substr(start, dot - start) + ":\n";
      indent += "  ";
    }
    nested += indent + key.substr(start) + ": " + value + "\n";
    pipeline::PipelineOptions o;
    pipeline::RunnerOptions r;
    try {
      pipeline::applyConfigText(nested, "config", &o, &r);
    } catch (const io::InputError& e) {
      std::string what = e.what();
      const std::size_t cut = what.find(key + ": ");
      what = cut != std::string::npos ? what.substr(cut + key.size() + 2) : what;
      const std::size_t paren = what.find(" (line");
      fail(path, what.substr(0, paren), at);
    }
  }

  std::string file_, base_;
};

const std::vector<std::string> kVariantNames = {"full", "no_voxel_selection", "no_management",
                                                "no_map_points"};

// msckf.map_points.enabled after the overrides (the default is off).
bool mapPointsOn(const ConfigOverrides& a, const ConfigOverrides& b) {
  bool on = false;
  for (const ConfigOverrides* c : {&a, &b})
    for (const auto& [k, v] : *c)
      if (k == "msckf.map_points.enabled") on = v == "true" || v == "True" || v == "TRUE";
  return on;
}

// The preset's options with the level's values applied; false for an unknown preset.
bool resolveNoise(const NoiseLevel& n, sim::EventGeneratorOptions* ev, sim::NoiseOptions* nz) {
  if (!sim::eventGeneratorPreset(n.preset, ev) || !sim::noisePreset(n.preset, nz)) return false;
  const std::map<std::string, double*> fields = {
      {"events.threshold_mismatch", &ev->threshold_mismatch},
      {"events.threshold_noise", &ev->threshold_noise},
      {"events.refractory_period", &ev->refractory_period},
      {"events.lowpass_cutoff_hz", &ev->lowpass_cutoff_hz},
      {"noise.shot_rate_hz", &nz->shot_rate_hz},
      {"noise.shot_dark_gain", &nz->shot_dark_gain},
      {"noise.leak_rate_hz", &nz->leak_rate_hz},
      {"noise.hot_pixel_fraction", &nz->hot_pixel_fraction},
      {"noise.hot_pixel_rate_hz", &nz->hot_pixel_rate_hz},
      {"noise.timestamp_jitter", &nz->timestamp_jitter},
      {"noise.drop_probability", &nz->drop_probability}};
  for (const auto& [k, v] : n.values) *fields.at(k) = v;
  return true;
}

}  // namespace

std::vector<std::pair<std::string, double>> NoiseLevel::effective() const {
  sim::EventGeneratorOptions ev;
  sim::NoiseOptions nz;
  if (!resolveNoise(*this, &ev, &nz)) return {};
  return {
      {"background_rate_hz", nz.shot_rate_hz},     {"shot_dark_gain", nz.shot_dark_gain},
      {"leak_rate_hz", nz.leak_rate_hz},           {"hot_pixel_fraction", nz.hot_pixel_fraction},
      {"hot_pixel_rate_hz", nz.hot_pixel_rate_hz}, {"jitter_s", nz.timestamp_jitter},
      {"drop_probability", nz.drop_probability},   {"threshold_mismatch", ev.threshold_mismatch},
      {"threshold_noise", ev.threshold_noise},     {"refractory_period_s", ev.refractory_period},
      {"lowpass_cutoff_hz", ev.lowpass_cutoff_hz}};
}

const std::vector<std::string>& builtinVariantNames() { return kVariantNames; }

bool builtinVariant(const std::string& name, Variant* out) {
  const std::string k = "msckf.map_points.";
  Variant v;
  v.name = name;
  if (name == "full") {
    v.label = "full";
    v.config = {{k + "enabled", "true"},
                {k + "selection.mode", "voxel"},
                {k + "management.enabled", "true"}};
  } else if (name == "no_voxel_selection") {
    v.label = "w/o voxel-based selection";
    v.config = {{k + "enabled", "true"},
                {k + "selection.mode", "sequential"},
                {k + "management.enabled", "true"}};
  } else if (name == "no_management") {
    v.label = "w/o voxel-aware management";
    v.config = {{k + "enabled", "true"},
                {k + "selection.mode", "voxel"},
                {k + "management.enabled", "false"}};
  } else if (name == "no_map_points") {
    v.label = "no map points";
    v.config = {{k + "enabled", "false"}};
  } else {
    return false;
  }
  v.map_points = mapPointsOn(v.config, {});
  *out = v;
  return true;
}

SweepSpec parseSweepText(const std::string& text, const std::string& file,
                         const std::string& base_dir) {
  const Reader rd(file, base_dir);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw io::InputError(file, e.mark.line >= 0 ? "line " + std::to_string(e.mark.line + 1) : "",
                         "bad YAML: " + e.msg);
  }
  if (root.IsNull()) throw io::InputError(file, "", "empty sweep file");
  SweepSpec s;
  s.file = file;
  try {
    const auto top = rd.map(root, "",
                            {"name", "scenes", "trajectories", "rigs", "noise", "seeds", "variants",
                             "simulation", "run", "evaluation", "report"});
    for (const char* required : {"scenes", "trajectories", "rigs", "noise", "seeds", "variants"})
      if (!top.count(required)) rd.fail(required, "missing (required)", root);
    s.name = top.count("name") ? rd.name(top.at("name"), "name") : fs::path(file).stem().string();
    if (!validName(s.name)) s.name = "sweep";

    // Names must be unique per list: they name folders and report rows.
    auto unique = [&](std::set<std::string>* seen, const std::string& name, const std::string& path,
                      const YAML::Node& at) {
      if (!seen->insert(name).second) rd.fail(path, "'" + name + "' is given twice", at);
    };

    std::set<std::string> names;
    const auto scenes = rd.list(top.at("scenes"), "scenes");
    for (std::size_t i = 0; i < scenes.size(); ++i) {
      const std::string p = "scenes[" + std::to_string(i) + "]";
      SceneSpec sc;
      if (scenes[i].IsMap()) {
        const auto m = rd.map(scenes[i], p, {"name", "file"});
        if (!m.count("name") || !m.count("file")) rd.fail(p, "expected {name, file}", scenes[i]);
        sc.name = rd.name(m.at("name"), p + ".name");
        sc.file = rd.file(m.at("file"), p + ".file");
      } else {
        sc.name = rd.name(scenes[i], p);
        sc.file = rd.sceneByName(sc.name, scenes[i], p);
      }
      unique(&names, sc.name, p, scenes[i]);
      s.scenes.push_back(sc);
    }

    names.clear();
    const auto trajs = rd.list(top.at("trajectories"), "trajectories");
    for (std::size_t i = 0; i < trajs.size(); ++i) {
      const std::string p = "trajectories[" + std::to_string(i) + "]";
      const auto m = rd.map(trajs[i], p, {"motion", "seed", "duration"});
      for (const char* k : {"motion", "duration"})
        if (!m.count(k)) rd.fail(p + "." + k, "missing (required)", trajs[i]);
      TrajectorySpec t;
      t.motion = rd.scalar(m.at("motion"), p + ".motion");
      if (t.motion != "handheld" && t.motion != "driving")
        rd.fail(p + ".motion", "expected handheld or driving, got '" + t.motion + "'",
                m.at("motion"));
      if (m.count("seed")) {
        const int64_t seed = rd.integer(m.at("seed"), p + ".seed");
        if (seed < 0) rd.fail(p + ".seed", "must be >= 0", m.at("seed"));
        t.seed = static_cast<uint64_t>(seed);
      }
      t.duration = rd.number(m.at("duration"), p + ".duration");
      if (!(t.duration > 0.0)) rd.fail(p + ".duration", "must be > 0 s", m.at("duration"));
      unique(&names, t.name(), p, trajs[i]);
      s.trajectories.push_back(t);
    }

    names.clear();
    const auto rigs = rd.list(top.at("rigs"), "rigs");
    for (std::size_t i = 0; i < rigs.size(); ++i) {
      const std::string p = "rigs[" + std::to_string(i) + "]";
      RigSpec r;
      if (rigs[i].IsMap()) {
        const auto m = rd.map(rigs[i], p, {"name", "file"});
        if (!m.count("name") || !m.count("file")) rd.fail(p, "expected {name, file}", rigs[i]);
        r.name = rd.name(m.at("name"), p + ".name");
        r.spec = rd.file(m.at("file"), p + ".file");
      } else {
        r.name = rd.name(rigs[i], p);
        core::RigCalibration probe;
        if (!sim::rigPreset(r.name, &probe))
          rd.fail(p,
                  "unknown rig preset '" + r.name +
                      "' (vector, dsec, rpg, or {name: ..., file: calib.yaml})",
                  rigs[i]);
        r.spec = r.name;
      }
      unique(&names, r.name, p, rigs[i]);
      s.rigs.push_back(r);
    }

    names.clear();
    const auto noise = rd.list(top.at("noise"), "noise");
    for (std::size_t i = 0; i < noise.size(); ++i) {
      const std::string p = "noise[" + std::to_string(i) + "]";
      NoiseLevel n;
      std::vector<std::string> allowed = {"name", "preset"};
      for (const auto& [k, v] : noiseKeys()) allowed.push_back(k);
      if (noise[i].IsMap()) {
        const auto m = rd.map(noise[i], p, allowed);
        if (!m.count("name")) rd.fail(p + ".name", "missing (required)", noise[i]);
        n.name = rd.name(m.at("name"), p + ".name");
        if (m.count("preset")) n.preset = rd.scalar(m.at("preset"), p + ".preset");
        // File order, so the noise YAML (and the dataset's recipe) follow the sweep file.
        for (const auto& kv : noise[i]) {
          const std::string key = kv.first.Scalar();
          const auto it = std::find_if(noiseKeys().begin(), noiseKeys().end(),
                                       [&](const auto& e) { return e.first == key; });
          if (it != noiseKeys().end())
            n.values.emplace_back(it->second, rd.number(kv.second, p + "." + key));
        }
      } else {
        n.name = rd.name(noise[i], p);
        n.preset = n.name;
      }
      const YAML::Node& at =
          noise[i].IsMap() ? noise[i]["preset"] ? noise[i]["preset"] : noise[i] : noise[i];
      sim::EventGeneratorOptions ev;
      sim::NoiseOptions nz;
      // The values as esvio_sim will check them (simulator/sim/noise_config.cpp).
      if (!resolveNoise(n, &ev, &nz))
        rd.fail(noise[i].IsMap() ? p + ".preset" : p,
                "unknown noise preset '" + n.preset + "' (" + sim::noisePresetList() + ")", at);
      for (const std::string& err : {ev.validate(), nz.validate()})
        if (!err.empty()) {
          const std::string field = err.substr(0, err.find(':'));
          std::string key = field;
          for (const auto& [friendly, internal] : noiseKeys())
            if (internal.substr(internal.find('.') + 1) == field) key = friendly;
          rd.fail(p + "." + key, err.substr(err.find(':') + 2), noise[i]);
        }
      unique(&names, n.name, p, noise[i]);
      s.noise.push_back(n);
    }

    std::set<uint64_t> seeds;
    const auto seed_list = rd.list(top.at("seeds"), "seeds");
    for (std::size_t i = 0; i < seed_list.size(); ++i) {
      const std::string p = "seeds[" + std::to_string(i) + "]";
      const int64_t v = rd.integer(seed_list[i], p);
      if (v < 0) rd.fail(p, "must be >= 0", seed_list[i]);
      if (!seeds.insert(static_cast<uint64_t>(v)).second)
        rd.fail(p, "seed " + std::to_string(v) + " is given twice", seed_list[i]);
      s.seeds.push_back(static_cast<uint64_t>(v));
    }

    if (top.count("simulation")) {
      const auto m = rd.map(top.at("simulation"), "simulation",
                            {"interpolation", "supersampling", "max_render_rate", "min_render_rate",
                             "warp_render_px", "warp_sample_px", "warp_paths", "gt_rate"});
      SimulationSettings& sim = s.simulation;
      if (m.count("interpolation")) {
        sim.interpolation = rd.scalar(m.at("interpolation"), "simulation.interpolation");
        if (sim.interpolation != "warp" && sim.interpolation != "linear")
          rd.fail("simulation.interpolation", "expected warp or linear", m.at("interpolation"));
      }
      if (m.count("supersampling")) {
        const int64_t k = rd.integer(m.at("supersampling"), "simulation.supersampling");
        if (k < 1 || k > 8)
          rd.fail("simulation.supersampling", "must be in [1, 8]", m.at("supersampling"));
        sim.supersampling = static_cast<int>(k);
      }
      for (const auto& [key, field] :
           std::vector<std::pair<std::string, double*>>{{"max_render_rate", &sim.max_render_rate},
                                                        {"min_render_rate", &sim.min_render_rate},
                                                        {"warp_render_px", &sim.warp_render_px},
                                                        {"warp_sample_px", &sim.warp_sample_px},
                                                        {"gt_rate", &sim.gt_rate}})
        if (m.count(key)) {
          *field = rd.number(m.at(key), "simulation." + key);
          if (*field < 0.0 || (key != "gt_rate" && *field == 0.0))
            rd.fail("simulation." + key, key == "gt_rate" ? "must be >= 0" : "must be > 0",
                    m.at(key));
        }
      if (m.count("warp_paths")) {
        sim.warp_paths = rd.scalar(m.at("warp_paths"), "simulation.warp_paths");
        if (sim.warp_paths != "curved" && sim.warp_paths != "straight")
          rd.fail("simulation.warp_paths", "expected curved or straight", m.at("warp_paths"));
      }
      // esvio_sim refuses the warp's options with the linear mode; say so here, before any run.
      for (const std::string key : {"warp_render_px", "warp_sample_px", "warp_paths"})
        if (m.count(key) && sim.interpolation != "warp")
          rd.fail("simulation." + key, "only with simulation.interpolation: warp", m.at(key));
    }

    if (top.count("run")) {
      const auto m = rd.map(top.at("run"), "run", {"features", "init", "max_duration", "config"});
      RunSettings& r = s.run;
      if (m.count("features")) {
        r.features = rd.scalar(m.at("features"), "run.features");
        if (r.features != "events" && r.features != "gt")
          rd.fail("run.features", "expected events or gt", m.at("features"));
      }
      if (m.count("init")) {
        r.init = rd.scalar(m.at("init"), "run.init");
        if (r.init != "auto" && r.init != "groundtruth")
          rd.fail("run.init", "expected auto or groundtruth", m.at("init"));
      }
      if (m.count("max_duration")) {
        r.max_duration = rd.number(m.at("max_duration"), "run.max_duration");
        if (r.max_duration < 0.0) rd.fail("run.max_duration", "must be >= 0", m.at("max_duration"));
      }
      if (m.count("config")) rd.config(m.at("config"), "run.config", &r.config);
      if (r.features == "gt" && !(s.simulation.gt_rate > 0.0))
        rd.fail("run.features", "gt needs simulation.gt_rate > 0 (ground-truth tracks)",
                m.at("features"));
    }

    names.clear();
    const auto vars = rd.list(top.at("variants"), "variants");
    for (std::size_t i = 0; i < vars.size(); ++i) {
      const std::string p = "variants[" + std::to_string(i) + "]";
      Variant v;
      if (vars[i].IsMap()) {
        const auto m = rd.map(vars[i], p, {"name", "label", "base", "config"});
        if (!m.count("name")) rd.fail(p + ".name", "missing (required)", vars[i]);
        v.name = rd.name(m.at("name"), p + ".name");
        if (m.count("base")) {
          const std::string base = rd.scalar(m.at("base"), p + ".base");
          if (!builtinVariant(base, &v))
            rd.fail(p + ".base",
                    "unknown built-in variant '" + base +
                        "' (full, no_voxel_selection, no_management, no_map_points)",
                    m.at("base"));
          v.name = rd.name(m.at("name"), p + ".name");
        } else if (builtinVariant(v.name, &v)) {
          rd.fail(p + ".name",
                  "'" + v.name +
                      "' is a built-in variant: give it by name, or use "
                      "another name with base: " +
                      v.name,
                  m.at("name"));
        } else {
          v.config.clear();
        }
        v.label = m.count("label") ? rd.scalar(m.at("label"), p + ".label") : v.name;
        if (m.count("config")) rd.config(m.at("config"), p + ".config", &v.config);
        if (!m.count("config") && !m.count("base"))
          rd.fail(p, "a variant of its own needs config (or base)", vars[i]);
      } else {
        const std::string name = rd.name(vars[i], p);
        if (!builtinVariant(name, &v))
          rd.fail(p,
                  "unknown variant '" + name +
                      "' (built-in: full, no_voxel_selection, no_management, no_map_points; "
                      "or {name, base, config})",
                  vars[i]);
      }
      v.map_points = mapPointsOn(s.run.config, v.config);
      unique(&names, v.name, p, vars[i]);
      s.variants.push_back(v);
    }

    if (top.count("evaluation")) {
      const auto m = rd.map(top.at("evaluation"), "evaluation",
                            {"purity_abs_m", "purity_rel", "noise_support_radius_px"});
      EvaluationSettings& e = s.evaluation;
      if (m.count("purity_abs_m")) {
        e.purity_abs_m = rd.number(m.at("purity_abs_m"), "evaluation.purity_abs_m");
        if (!(e.purity_abs_m > 0.0))
          rd.fail("evaluation.purity_abs_m", "must be > 0", m.at("purity_abs_m"));
      }
      if (m.count("purity_rel")) {
        e.purity_rel = rd.number(m.at("purity_rel"), "evaluation.purity_rel");
        if (e.purity_rel < 0.0)
          rd.fail("evaluation.purity_rel", "must be >= 0", m.at("purity_rel"));
      }
      if (m.count("noise_support_radius_px")) {
        const int64_t r =
            rd.integer(m.at("noise_support_radius_px"), "evaluation.noise_support_radius_px");
        if (r < -1 || r > 50)
          rd.fail("evaluation.noise_support_radius_px", "must be -1 (auto) or in [0, 50]",
                  m.at("noise_support_radius_px"));
        e.noise_support_radius_px = static_cast<int>(r);
      }
    }

    if (top.count("report")) {
      const auto m = rd.map(top.at("report"), "report", {"trajectory"});
      if (m.count("trajectory")) {
        const std::string p = "report.trajectory";
        const YAML::Node& n = m.at("trajectory");
        const auto t = rd.map(n, p, {"sequence", "noise", "seed", "variant"});
        JobSelector& j = s.report_trajectory;
        if (t.count("sequence")) j.sequence = rd.scalar(t.at("sequence"), p + ".sequence");
        if (t.count("noise")) j.noise = rd.scalar(t.at("noise"), p + ".noise");
        if (t.count("variant")) j.variant = rd.scalar(t.at("variant"), p + ".variant");
        if (t.count("seed")) j.seed = rd.integer(t.at("seed"), p + ".seed");
        auto has = [](const auto& list, const std::string& name, auto nameOf) {
          return std::any_of(list.begin(), list.end(),
                             [&](const auto& e) { return nameOf(e) == name; });
        };
        if (!j.noise.empty() && !has(s.noise, j.noise, [](const NoiseLevel& l) { return l.name; }))
          rd.fail(p + ".noise", "no noise level '" + j.noise + "' in the sweep", t.at("noise"));
        if (!j.variant.empty() &&
            !has(s.variants, j.variant, [](const Variant& v) { return v.name; }))
          rd.fail(p + ".variant", "no variant '" + j.variant + "' in the sweep", t.at("variant"));
        if (j.seed >= 0 && !seeds.count(static_cast<uint64_t>(j.seed)))
          rd.fail(p + ".seed", "no seed " + std::to_string(j.seed) + " in the sweep", t.at("seed"));
        // The sequence name is checked against the expanded sequences (jobs.cpp).
      }
    }
  } catch (const YAML::Exception& e) {
    throw io::InputError(file, e.mark.line >= 0 ? "line " + std::to_string(e.mark.line + 1) : "",
                         "bad YAML: " + e.msg);
  }
  return s;
}

SweepSpec loadSweepFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || fs::is_directory(path)) throw io::InputError(path, "", "cannot open sweep file");
  std::stringstream ss;
  ss << in.rdbuf();
  fs::path base = fs::path(path).parent_path();
  if (base.empty()) base = ".";
  return parseSweepText(ss.str(), path, base.string());
}

}  // namespace esvio::tools::sweep
