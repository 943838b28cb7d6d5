#include "tools/esvio_sweep/jobs.h"

#include <sstream>
#include <stdexcept>

#include "estimator/core/output_version.h"
#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"

namespace esvio::tools::sweep {

std::string DatasetNode::recipe() const {
  std::string r = "tool " + tool + "\n";
  // What the tool writes for these arguments also depends on its defaults (core/output_version.h).
  r += "simulator output version " + std::string(core::kSimulatorOutputVersion) + "\n";
  for (const std::string& a : args) r += "arg " + a + "\n";
  for (const auto& [name, text] : files)
    r += "file " + name + "\n" + text + "end of " + name + "\n";
  return r;
}

std::string Job::line() const {
  return "sequence=" + sequence_name + " noise=" + noise_name + " seed=" + std::to_string(seed) +
         " variant=" + variant_name;
}

std::string Job::id() const {
  return sequence_name + "/" + noise_name + "/seed" + std::to_string(seed) + "/" + variant_name;
}

namespace {

// The one place that decides how the dataset of (sequence, noise level, seed) is made.
//
// Today: one esvio_sim run per dataset that simulates the noise level directly (--noise with the
// level's preset or YAML, --seed the job seed, --trajectory-seed the trajectory's, so that every
// seed and noise level sees the same motion). One node per (sequence, noise, seed).
//
// With esvio_noise (adds background, leak, hot-pixel, jitter and drop noise to a finished
// dataset; threshold mismatch, threshold noise, refractory period and bandwidth stay
// simulation-time): two nodes per dataset instead,
//   base  "<sequence>/sim-<events.* values>/seed<trajectory seed>": esvio_sim with a noise YAML of
//         preset clean plus the level's events.* values, shared by every noise level with the
//         same events.* values and by every seed;
//   noise "<sequence>/<noise>/seed<seed>": tool esvio_noise, args --in {input} --noise
//         {dir}/noise.yaml (the level's noise.* values) --seed <seed> --out {out}, input = base.
// Jobs keep pointing at the noise node; the scheduler and ensureDataset already follow `input`.
int addDataset(SweepPlan* plan, const Sequence& seq, int noise, uint64_t seed) {
  const SweepSpec& s = plan->spec;
  const SceneSpec& scene = s.scenes[seq.scene];
  const TrajectorySpec& traj = s.trajectories[seq.trajectory];
  const RigSpec& rig = s.rigs[seq.rig];
  const NoiseLevel& level = s.noise[noise];
  const SimulationSettings& sim = s.simulation;
  DatasetNode n;
  n.key = seq.name + "/" + level.name + "/seed" + std::to_string(seed);
  n.tool = "esvio_sim";
  std::string noise_arg = level.preset;
  if (!level.values.empty() || level.name != level.preset) {
    n.files.emplace_back("noise.yaml", level.yaml());
    noise_arg = "{dir}/noise.yaml";
  }
  n.args = {"--scene",
            scene.file,
            "--rig",
            rig.spec,
            "--trajectory",
            traj.motion,
            "--trajectory-seed",
            std::to_string(traj.seed),
            "--duration",
            io::formatDouble(traj.duration),
            "--noise",
            noise_arg,
            "--seed",
            std::to_string(seed),
            "--interpolation",
            sim.interpolation,
            "--supersampling",
            std::to_string(sim.supersampling)};
  if (sim.max_render_rate > 0)
    n.args.insert(n.args.end(), {"--max-render-rate", io::formatDouble(sim.max_render_rate)});
  if (sim.min_render_rate > 0)
    n.args.insert(n.args.end(), {"--min-render-rate", io::formatDouble(sim.min_render_rate)});
  if (sim.warp_render_px > 0)
    n.args.insert(n.args.end(), {"--warp-render-px", io::formatDouble(sim.warp_render_px)});
  if (sim.warp_sample_px > 0)
    n.args.insert(n.args.end(), {"--warp-sample-px", io::formatDouble(sim.warp_sample_px)});
  if (sim.warp_paths == "straight") n.args.push_back("--warp-straight-paths");
  if (sim.gt_rate > 0)
    n.args.insert(n.args.end(), {"--gt-features", io::formatDouble(sim.gt_rate)});
  n.args.insert(n.args.end(), {"--quiet", "--out", "{out}"});
  plan->datasets.push_back(n);
  return static_cast<int>(plan->datasets.size()) - 1;
}

std::string normalise(const std::string& line) {
  std::stringstream ss(line);
  std::string w, out;
  while (ss >> w) out += (out.empty() ? "" : " ") + w;
  return out;
}

}  // namespace

SweepPlan expandSweep(const SweepSpec& spec) {
  SweepPlan plan;
  plan.spec = spec;
  for (std::size_t a = 0; a < spec.scenes.size(); ++a)
    for (std::size_t b = 0; b < spec.trajectories.size(); ++b)
      for (std::size_t c = 0; c < spec.rigs.size(); ++c) {
        Sequence q;
        q.scene = static_cast<int>(a);
        q.trajectory = static_cast<int>(b);
        q.rig = static_cast<int>(c);
        q.name = spec.scenes[a].name + "-" + spec.trajectories[b].name() + "-" + spec.rigs[c].name;
        plan.sequences.push_back(q);
      }
  for (std::size_t q = 0; q < plan.sequences.size(); ++q)
    for (std::size_t n = 0; n < spec.noise.size(); ++n)
      for (uint64_t seed : spec.seeds) {
        const int d = addDataset(&plan, plan.sequences[q], static_cast<int>(n), seed);
        for (std::size_t v = 0; v < spec.variants.size(); ++v) {
          Job j;
          j.sequence = static_cast<int>(q);
          j.noise = static_cast<int>(n);
          j.variant = static_cast<int>(v);
          j.seed = seed;
          j.dataset = d;
          j.sequence_name = plan.sequences[q].name;
          j.noise_name = spec.noise[n].name;
          j.variant_name = spec.variants[v].name;
          plan.jobs.push_back(j);
        }
      }

  const JobSelector& sel = spec.report_trajectory;
  if (!sel.sequence.empty()) {
    bool found = false;
    for (const Sequence& q : plan.sequences) found = found || q.name == sel.sequence;
    if (!found) {
      std::string list;
      for (const Sequence& q : plan.sequences) list += (list.empty() ? "" : ", ") + q.name;
      throw io::InputError(spec.file, "report.trajectory.sequence",
                           "no sequence '" + sel.sequence + "' in the sweep (" + list + ")");
    }
  }
  const std::string want_seq = sel.sequence.empty() ? plan.sequences.front().name : sel.sequence;
  const std::string want_noise = sel.noise.empty() ? spec.noise.back().name : sel.noise;
  const std::string want_var = sel.variant.empty() ? spec.variants.front().name : sel.variant;
  const uint64_t want_seed = sel.seed >= 0 ? static_cast<uint64_t>(sel.seed) : spec.seeds.front();
  for (std::size_t i = 0; i < plan.jobs.size(); ++i) {
    const Job& j = plan.jobs[i];
    if (j.sequence_name == want_seq && j.noise_name == want_noise && j.variant_name == want_var &&
        j.seed == want_seed)
      plan.plotted_job = static_cast<int>(i);
  }
  return plan;
}

int findJob(const SweepPlan& plan, const std::string& line) {
  const std::string want = normalise(line);
  for (std::size_t i = 0; i < plan.jobs.size(); ++i)
    if (plan.jobs[i].line() == want) return static_cast<int>(i);
  throw std::invalid_argument("--job: '" + want + "' is no job of " + plan.spec.file +
                              " (esvio_sweep " + plan.spec.file + " --list prints them)");
}

int findDataset(const SweepPlan& plan, const std::string& key) {
  const std::string want = normalise(key);
  for (std::size_t i = 0; i < plan.datasets.size(); ++i)
    if (plan.datasets[i].key == want) return static_cast<int>(i);
  throw std::invalid_argument("--dataset: '" + want + "' is no dataset of " + plan.spec.file +
                              " (esvio_sweep " + plan.spec.file + " --list-datasets prints them)");
}

}  // namespace esvio::tools::sweep
