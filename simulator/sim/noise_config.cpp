#include "simulator/sim/noise_config.h"

#include <stdexcept>
#include <utility>
#include <vector>

#include "estimator/io/input_error.h"
#include "estimator/io/yaml_strict.h"

namespace esvio::sim {

namespace {

// One block of numbers (events: or noise:), every key known, every value a finite number.
void applyBlock(const io::yaml::Reader& r, const YAML::Node& root, const std::string& name,
                const std::vector<std::pair<std::string, double*>>& fields) {
  const YAML::Node block = r.optional(root, "", name);
  if (!block.IsDefined()) return;
  std::vector<std::string> names;
  for (const auto& f : fields) names.push_back(f.first);
  r.allowKeys(block, name, names);
  for (const auto& [key, field] : fields) r.optionalNumber(block, name, key, field);
}

}  // namespace

NoiseConfig loadNoiseConfig(const std::string& spec) {
  NoiseConfig cfg;
  cfg.name = spec;
  std::string preset = spec;
  YAML::Node root;
  const io::yaml::Reader r(spec);
  const bool is_file =
      spec.find('/') != std::string::npos || spec.ends_with(".yaml") || spec.ends_with(".yml");
  if (is_file) {
    root = io::yaml::loadFile(spec, "noise config");
    r.allowKeys(root, "", {"preset", "events", "noise"});
    preset = "default";
    r.optionalText(root, "", "preset", &preset);
  }
  if (!eventGeneratorPreset(preset, &cfg.events) || !noisePreset(preset, &cfg.noise)) {
    if (is_file) throw io::InputError(spec, "preset", "unknown preset '" + preset + "'");
    throw std::invalid_argument("unknown noise preset '" + preset + "' (" + noisePresetList() +
                                ", or a .yaml file)");
  }
  if (is_file) {
    EventGeneratorOptions& e = cfg.events;
    applyBlock(r, root, "events",
               {{"C_pos", &e.C_pos},
                {"C_neg", &e.C_neg},
                {"threshold_mismatch", &e.threshold_mismatch},
                {"threshold_noise", &e.threshold_noise},
                {"min_threshold", &e.min_threshold},
                {"refractory_period", &e.refractory_period},
                {"log_eps", &e.log_eps},
                {"lowpass_cutoff_hz", &e.lowpass_cutoff_hz}});
    NoiseOptions& n = cfg.noise;
    applyBlock(r, root, "noise",
               {{"shot_rate_hz", &n.shot_rate_hz},
                {"shot_dark_gain", &n.shot_dark_gain},
                {"leak_rate_hz", &n.leak_rate_hz},
                {"hot_pixel_fraction", &n.hot_pixel_fraction},
                {"hot_pixel_rate_hz", &n.hot_pixel_rate_hz},
                {"timestamp_jitter", &n.timestamp_jitter},
                {"drop_probability", &n.drop_probability}});
    if (std::string err = cfg.events.validate(); !err.empty())
      throw io::InputError(spec, "events." + err.substr(0, err.find(':')), err);
    if (std::string err = cfg.noise.validate(); !err.empty())
      throw io::InputError(spec, "noise." + err.substr(0, err.find(':')), err);
  }
  return cfg;
}

}  // namespace esvio::sim
