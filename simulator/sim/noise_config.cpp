#include "simulator/sim/noise_config.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <functional>
#include <map>
#include <stdexcept>

#include "estimator/io/input_error.h"

namespace esvio::sim {

namespace {
using Setter = std::function<void(double)>;

void applyBlock(const std::string& file, const YAML::Node& block, const std::string& name,
                const std::map<std::string, Setter>& fields) {
  if (!block) return;
  if (!block.IsMap()) throw io::InputError(file, name, "expected a map");
  for (const auto& kv : block) {
    const std::string key = kv.first.as<std::string>();
    const auto it = fields.find(key);
    if (it == fields.end()) throw io::InputError(file, name + "." + key, "unknown key");
    double v = 0.0;
    try {
      v = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      throw io::InputError(file, name + "." + key, "expected a number");
    }
    it->second(v);
  }
}
}  // namespace

NoiseConfig loadNoiseConfig(const std::string& spec) {
  NoiseConfig cfg;
  cfg.name = spec;
  std::string preset = spec;
  YAML::Node root;
  const bool is_file = spec.find('/') != std::string::npos || spec.ends_with(".yaml") ||
                       spec.ends_with(".yml");
  if (is_file) {
    if (!std::filesystem::exists(spec)) throw io::InputError(spec, "", "no such file");
    try {
      root = YAML::LoadFile(spec);
    } catch (const YAML::Exception& e) {
      throw io::InputError(spec, "line " + std::to_string(e.mark.line + 1), e.msg);
    }
    if (!root.IsMap()) throw io::InputError(spec, "", "expected a map at the top level");
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      if (key != "preset" && key != "events" && key != "noise")
        throw io::InputError(spec, key, "unknown key (expected preset, events, noise)");
    }
    preset = root["preset"] ? root["preset"].as<std::string>() : "default";
  }
  if (!eventGeneratorPreset(preset, &cfg.events) || !noisePreset(preset, &cfg.noise)) {
    if (is_file) throw io::InputError(spec, "preset", "unknown preset '" + preset + "'");
    throw std::invalid_argument("unknown noise preset '" + preset +
                                "' (clean, default, noisy, extreme, or a .yaml file)");
  }
  if (is_file) {
    EventGeneratorOptions& e = cfg.events;
    applyBlock(spec, root["events"], "events",
               {{"C_pos", [&](double v) { e.C_pos = v; }},
                {"C_neg", [&](double v) { e.C_neg = v; }},
                {"threshold_mismatch", [&](double v) { e.threshold_mismatch = v; }},
                {"threshold_noise", [&](double v) { e.threshold_noise = v; }},
                {"min_threshold", [&](double v) { e.min_threshold = v; }},
                {"refractory_period", [&](double v) { e.refractory_period = v; }},
                {"log_eps", [&](double v) { e.log_eps = v; }},
                {"lowpass_cutoff_hz", [&](double v) { e.lowpass_cutoff_hz = v; }}});
    NoiseOptions& n = cfg.noise;
    applyBlock(spec, root["noise"], "noise",
               {{"shot_rate_hz", [&](double v) { n.shot_rate_hz = v; }},
                {"shot_dark_gain", [&](double v) { n.shot_dark_gain = v; }},
                {"leak_rate_hz", [&](double v) { n.leak_rate_hz = v; }},
                {"hot_pixel_fraction", [&](double v) { n.hot_pixel_fraction = v; }},
                {"hot_pixel_rate_hz", [&](double v) { n.hot_pixel_rate_hz = v; }},
                {"timestamp_jitter", [&](double v) { n.timestamp_jitter = v; }},
                {"drop_probability", [&](double v) { n.drop_probability = v; }}});
    if (std::string err = cfg.events.validate(); !err.empty())
      throw io::InputError(spec, "events." + err.substr(0, err.find(':')), err);
    if (std::string err = cfg.noise.validate(); !err.empty())
      throw io::InputError(spec, "noise." + err.substr(0, err.find(':')), err);
  }
  return cfg;
}

}  // namespace esvio::sim
