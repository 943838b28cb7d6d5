#include "tests/fuzz/fuzz_targets.h"

#include "estimator/pipeline/pipeline_config.h"
#include "estimator/pipeline/pipeline_options.h"

// The targets of the readers in estimator/pipeline (a separate file: the io targets' fuzz
// binaries then need only the io library).
namespace esvio::fuzz {
namespace fs = std::filesystem;

namespace {

void pipelineConfig(const fs::path&, const uint8_t* d, std::size_t n) {
  pipeline::PipelineOptions o;
  pipeline::RunnerOptions r;
  pipeline::applyConfigText(std::string(reinterpret_cast<const char*>(d), n), "opts.yaml", &o, &r);
  // What esvio_run does next; an invalid value is a message, never a crash.
  if (o.validate().empty() && r.validate().empty()) pipeline::configValues(o, r);
}

}  // namespace

const std::vector<Target>& pipelineTargets() {
  static const std::vector<Target> t = {{"pipeline_config", &pipelineConfig}};
  return t;
}

const std::vector<Target>& targets() {
  static const std::vector<Target> all = [] {
    std::vector<Target> v = ioTargets();
    v.insert(v.end(), pipelineTargets().begin(), pipelineTargets().end());
    v.insert(v.end(), simTargets().begin(), simTargets().end());
    return v;
  }();
  return all;
}

}  // namespace esvio::fuzz
