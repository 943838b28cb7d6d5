// esvio_noise: adds the noise sources that need no render (shot, leak, hot pixels, timestamp
// jitter, drops) to an existing dataset directory and writes a complete new one, so a noise sweep
// renders each scene once (simulator/sim/post_noise.h, simulator/README.md).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "simulator/events/event_label.h"
#include "simulator/sim/post_noise.h"
#include "tools/common/cli.h"
#include "tools/common/progress_line.h"

using namespace esvio;

namespace {

constexpr const char* kFooter = R"(
Applied after the fact (through the simulator's NoiseInjector, labelled in labels_*.h5):
  shot noise at the uniform rate shot_rate_hz, leak, hot pixels, timestamp jitter, drops;
  jitter and drops act on every event, the input's included. The input's labels are kept (its
  noise stays labelled as noise); without labels files its events count as signal.
Simulation-time only (need the renders or the per-pixel generator state; use esvio_sim --noise):
  threshold_mismatch, threshold_noise, refractory_period, lowpass_cutoff_hz, C_pos, C_neg,
  min_threshold, log_eps (the 'events:' block) and shot_dark_gain (the shot rate's dependence on
  the rendered intensity). A noise YAML that sets one of them is refused; a preset name
  (default, noisy, extreme) is applied without them, and a note says which were left out.
Seeds: camera i's injector is seeded as esvio_sim seeds it, so --seed N places the hot pixels
where esvio_sim --seed N does; the other draws differ (same distribution).
Output: events_*.h5 and labels_*.h5 rewritten (merged, time-sorted), every other file of the input
copied byte for byte (sub-folders such as preview/ are not), meta.yaml saying what was done (the
input's meta.yaml under 'source'). Written to OUT.partial and renamed when complete.
)";

void showProgress(tools::ProgressLine& line, std::size_t done, std::size_t total, double span,
                  bool force = false) {
  const std::optional<double> wall = line.due(force);
  if (!wall) return;
  const double frac = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  const double eta = frac > 0 ? *wall * (1.0 - frac) / frac : 0.0;
  line.draw("%s %5.1f %% of %.2f s | %7.3f Mev/s | %6.1fx real time | ETA %s ",
            tools::progressBar(frac).c_str(), 100.0 * frac, span,
            *wall > 0 ? static_cast<double>(done) / *wall / 1e6 : 0.0,
            *wall > 0 ? frac * span / *wall : 0.0, tools::clockTime(eta).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Add noise to an existing dataset after the fact and write a new dataset"};
  std::string in_dir, out_dir, noise_spec, compression = "blosc";
  uint64_t seed = 1;
  double chunk = sim::PostNoiseOptions{}.chunk_duration;
  std::size_t chunk_events = sim::PostNoiseOptions{}.chunk_events;
  int threads = 2;
  bool overwrite = false, quiet = false;
  app.add_option("--in", in_dir, "dataset directory to read (esvio_sim's output, any noise)")
      ->required();
  app.add_option("--noise", noise_spec,
                 "preset (" + sim::noisePresetList() +
                     ": their background part) or a noise "
                     ".yaml (esvio_sim's format, background keys only)")
      ->required();
  app.add_option("--seed", seed, "seed of the added noise")->capture_default_str();
  app.add_option("--out", out_dir, "dataset directory to create")->required();
  app.add_flag("--overwrite", overwrite, "replace an existing --out directory");
  app.add_option("--compression", compression, "h5 compression of the output: none, gzip, blosc")
      ->capture_default_str();
  app.add_option("--chunk", chunk, "longest time chunk processed at once [s, whole ms]")
      ->capture_default_str();
  app.add_option("--chunk-events", chunk_events,
                 "most events per chunk and camera (memory: ~60 bytes each)")
      ->capture_default_str();
  app.add_option("--threads", threads, "1 or 2 (the output does not depend on it)")
      ->capture_default_str();
  app.add_flag("--quiet", quiet, "no progress line");
  app.footer(kFooter);
  const tools::CliOptions cli{.tool = "esvio_noise"};
  return tools::runCli(app, argc, argv, cli, [&] {
    tools::ProgressLine progress;  // its clock times the whole run, opening the input included
    const sim::PostNoiseSpec spec = sim::loadPostNoiseSpec(noise_spec);
    sim::PostNoiseOptions opt;
    opt.noise = spec.applied;
    opt.noise_name = spec.name;
    opt.not_applied = spec.not_applied;
    opt.seed = seed;
    opt.chunk_duration = chunk;
    opt.chunk_events = chunk_events;
    opt.threads = threads;
    opt.overwrite = overwrite;
    opt.compression = io::parseH5Compression(compression, "--compression");
    if (std::string e = opt.validate(); !e.empty()) {
      if (e.starts_with("chunk_duration")) throw std::invalid_argument("--chunk: " + e.substr(16));
      if (e.starts_with("chunk_events"))
        throw std::invalid_argument("--chunk-events: " + e.substr(14));
      if (e.starts_with("threads")) throw std::invalid_argument("--threads: " + e.substr(9));
      throw std::invalid_argument(e);
    }
    sim::PostNoise post(in_dir, opt);
    post.checkOutput(out_dir);
    if (!spec.not_applied.empty()) {
      std::string left;
      for (const auto& [key, value] : spec.not_applied) {
        char buf[96];
        std::snprintf(buf, sizeof(buf), "%s%s %g", left.empty() ? "" : ", ", key.c_str(), value);
        left += buf;
      }
      std::fprintf(stderr,
                   "esvio_noise: note: '%s' is applied without its simulation-time-only settings "
                   "(%s); simulate with them (esvio_sim --noise) to have them\n",
                   noise_spec.c_str(), left.c_str());
    }

    const std::size_t total = post.inputEvents();
    const double span = post.spanDuration();
    const sim::PostNoiseStats st = post.run(out_dir, [&](std::size_t done) {
      if (!quiet) showProgress(progress, done, total, span);
    });
    if (!quiet) {
      showProgress(progress, total, total, span, true);
      progress.finish();
    }
    const double wall = progress.elapsed();
    std::printf(
        "wrote %s: noise '%s' seed %llu over %.3f s of recording in %.2f s (%.1fx real "
        "time, %.2f M input events/s)\n",
        out_dir.c_str(), noise_spec.c_str(), static_cast<unsigned long long>(seed), span, wall,
        wall > 0 ? span / wall : 0.0, wall > 0 ? static_cast<double>(total) / wall / 1e6 : 0.0);
    for (int i = 0; i < 2; ++i) {
      const sim::PostNoiseCameraStats& c = st.cam[i];
      std::printf("  %-5s %10zu events:", i == 0 ? "left" : "right", c.events_out);
      for (int l = 0; l < sim::kNumEventLabels; ++l)
        std::printf(" %s %zu", sim::toString(static_cast<sim::EventLabel>(l)).c_str(),
                    c.labels_out[l]);
      std::printf("  (input %zu%s)\n", c.events_in, c.had_labels ? "" : ", no labels: all signal");
    }
    return 0;
  });
}
