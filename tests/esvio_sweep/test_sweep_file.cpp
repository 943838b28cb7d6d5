// The sweep file: strict parsing (every error names the file, the key and the line), the
// variants and noise levels it resolves to, and the job graph it expands to.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "estimator/io/input_error.h"
#include "tests/test_util.h"
#include "tools/esvio_sweep/jobs.h"
#include "tools/esvio_sweep/sweep_file.h"

using namespace esvio::tools::sweep;
namespace fs = std::filesystem;

namespace {

// A minimal valid sweep around one replaceable block; scenes by file so that the test needs no
// repository layout.
std::string sweepText(const std::string& extra = "", const std::string& noise = "[clean, default]",
                      const std::string& variants = "[full, no_map_points]") {
  return "name: t\n"
         "scenes: [{name: room, file: room.yaml}]\n"
         "trajectories:\n"
         "  - {motion: handheld, seed: 3, duration: 2}\n"
         "rigs: [rpg]\n"
         "noise: " +
         noise +
         "\n"
         "seeds: [1, 2]\n"
         "variants: " +
         variants + "\n" + extra;
}

struct Fixture {
  fs::path dir = esvio::test::scratchDir();
  Fixture() { esvio::test::writeFile(dir, "room.yaml", "name: room\nmeshes: []\n"); }
  SweepSpec parse(const std::string& text) const {
    return parseSweepText(text, "s.yaml", dir.string());
  }
  // The one-line error of a bad sweep file.
  std::string error(const std::string& text) const {
    try {
      parse(text);
    } catch (const esvio::io::InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
};

// The argument after `flag` on a dataset's esvio_sim command line, "(none)" without one.
std::string argAfter(const DatasetNode& d, const std::string& flag) {
  const auto it = std::find(d.args.begin(), d.args.end(), flag);
  return it == d.args.end() || it + 1 == d.args.end() ? std::string("(none)") : *(it + 1);
}

}  // namespace

TEST(SweepFile, ParsesTheFullExample) {
  Fixture f;
  const SweepSpec s = f.parse(sweepText(
      "simulation: {interpolation: linear, supersampling: 2, max_render_rate: 400}\n"
      "run: {features: events, init: groundtruth, max_duration: 1.5, config: {frontend: "
      "{frame_rate: 25}}}\n"
      "evaluation: {purity_abs_m: 0.03, purity_rel: 0.02, noise_support_radius_px: 4}\n"
      "report: {trajectory: {noise: clean, seed: 2, variant: no_map_points}}\n",
      "[clean, {name: bg, preset: default, background_rate_hz: 2.5, threshold_mismatch: 0.06, "
      "jitter_s: 1e-4, hot_pixel_fraction: 0.001}]",
      "[full, no_voxel_selection, no_management, no_map_points, {name: coarse, base: full, "
      "label: 0.6 m voxels, config: {msckf.map_points.map.voxel_size: 0.6}}]"));
  EXPECT_EQ(s.name, "t");
  ASSERT_EQ(s.scenes.size(), 1u);
  EXPECT_EQ(s.scenes[0].file, (f.dir / "room.yaml").string());
  EXPECT_EQ(s.trajectories[0].name(), "handheld-t3-2s");
  EXPECT_EQ(s.rigs[0].spec, "rpg");
  ASSERT_EQ(s.noise.size(), 2u);
  EXPECT_EQ(s.noise[1].preset, "default");
  EXPECT_EQ(s.noise[1].yaml(),
            "preset: default\nevents:\n  threshold_mismatch: 0.06\nnoise:\n  shot_rate_hz: 2.5\n"
            "  timestamp_jitter: 1e-04\n  hot_pixel_fraction: 0.001\n");
  // Effective values: the preset's (leak 0.05 Hz of "default") with the overrides.
  std::map<std::string, double> eff;
  for (const auto& [k, v] : s.noise[1].effective()) eff[k] = v;
  EXPECT_EQ(eff.at("background_rate_hz"), 2.5);
  EXPECT_EQ(eff.at("leak_rate_hz"), 0.05);
  EXPECT_EQ(eff.at("threshold_mismatch"), 0.06);
  EXPECT_EQ(eff.at("refractory_period_s"), 1e-4);
  EXPECT_EQ(s.seeds, (std::vector<uint64_t>{1, 2}));
  ASSERT_EQ(s.variants.size(), 5u);
  EXPECT_EQ(s.variants[1].label, "w/o voxel-based selection");
  EXPECT_TRUE(s.variants[0].map_points);
  EXPECT_FALSE(s.variants[3].map_points);
  EXPECT_TRUE(s.variants[4].map_points);  // base full
  EXPECT_EQ(s.variants[4].label, "0.6 m voxels");
  EXPECT_EQ(s.variants[4].config.back(),
            (std::pair<std::string, std::string>{"msckf.map_points.map.voxel_size", "0.6"}));
  EXPECT_EQ(s.simulation.interpolation, "linear");
  EXPECT_EQ(s.simulation.supersampling, 2);
  EXPECT_EQ(s.run.init, "groundtruth");
  EXPECT_EQ(s.run.max_duration, 1.5);
  EXPECT_EQ(s.run.config.front(),
            (std::pair<std::string, std::string>{"frontend.frame_rate", "25"}));
  EXPECT_EQ(s.evaluation.noise_support_radius_px, 4);
  EXPECT_EQ(s.report_trajectory.seed, 2);
}

TEST(SweepFile, EveryErrorNamesTheFileTheKeyAndTheLine) {
  Fixture f;
  // Unknown keys, at each level.
  EXPECT_EQ(f.error(sweepText("colour: red\n")),
            "s.yaml:colour: unknown key (expected one of: name, scenes, trajectories, rigs, noise, "
            "seeds, variants, simulation, run, evaluation, report) (line 9)");
  EXPECT_EQ(f.error(sweepText("", "[{name: x, backgroud_rate_hz: 1}]")).substr(0, 51),
            "s.yaml:noise[0].backgroud_rate_hz: unknown key (exp");
  EXPECT_NE(f.error(sweepText("", "[{name: x, backgroud_rate_hz: 1}]")).find("(line 6)"),
            std::string::npos);
  EXPECT_EQ(f.error(sweepText("simulation: {interpolaton: warp}\n")).substr(0, 45),
            "s.yaml:simulation.interpolaton: unknown key (");
  // esvio_run config keys and values, checked against esvio_run's own table.
  EXPECT_EQ(
      f.error(sweepText("", "[clean]", "[{name: v, config: {msckf.map_points.enabeld: true}}]")),
      "s.yaml:variants[0].config.msckf.map_points.enabeld: unknown esvio_run config key "
      "(estimator/pipeline/pipeline_config.h) (line 8)");
  EXPECT_EQ(f.error(sweepText("run:\n  config:\n    msckf:\n      max_clones: many\n")),
            "s.yaml:run.config.msckf.max_clones: expected an integer, got 'many' (line 12)");
  // Repeated keys, wrong types, values out of range, unknown names.
  EXPECT_EQ(f.error(sweepText("seeds: [4]\n")),
            "s.yaml:seeds: duplicate key (first at line 7) (line 9)");
  EXPECT_EQ(f.error(sweepText("", "[{name: x, hot_pixel_fraction: 2}]")),
            "s.yaml:noise[0].hot_pixel_fraction: must be in [0, 1] (line 6)");
  EXPECT_EQ(f.error(sweepText("", "[{name: x, jitter_s: fast}]")),
            "s.yaml:noise[0].jitter_s: expected a finite number, got 'fast' (line 6)");
  EXPECT_EQ(f.error(sweepText("", "[loud]")),
            "s.yaml:noise[0]: unknown noise preset 'loud' (clean, default, noisy, extreme, "
            "prophesee_gen3, dvxplorer) (line 6)");
  EXPECT_EQ(f.error(sweepText("", "[clean, clean]")),
            "s.yaml:noise[1]: 'clean' is given twice (line 6)");
  EXPECT_NE(f.error(sweepText("", "[clean]", "[fast]"))
                .find("s.yaml:variants[0]: unknown variant 'fast'"),
            std::string::npos);
  EXPECT_NE(f.error(sweepText("", "[clean]", "[{name: full, config: {}}]"))
                .find("'full' is a built-in variant"),
            std::string::npos);
  EXPECT_EQ(f.error(sweepText("run: {features: gt}\n")),
            "s.yaml:run.features: gt needs simulation.gt_rate > 0 (ground-truth tracks) (line 9)");
  EXPECT_EQ(f.error(sweepText("simulation: {interpolation: linear, warp_render_px: 6}\n")),
            "s.yaml:simulation.warp_render_px: only with simulation.interpolation: warp (line 9)");
  EXPECT_EQ(f.error(sweepText("report: {trajectory: {variant: none}}\n")),
            "s.yaml:report.trajectory.variant: no variant 'none' in the sweep (line 9)");
  auto withScenes = [&](const std::string& scenes) {
    std::string t = sweepText();
    return t.replace(t.find("scenes:"), t.find("trajectories:") - t.find("scenes:"),
                     "scenes: " + scenes + "\n");
  };
  EXPECT_EQ(
      f.error(withScenes("[{name: r, file: nowhere.yaml}]")),
      "s.yaml:scenes[0].file: no such file '" + (f.dir / "nowhere.yaml").string() + "' (line 2)");
  EXPECT_EQ(f.error(withScenes("[nosuchscene]")).substr(0, 48),
            "s.yaml:scenes[0]: no scene 'nosuchscene': scenes");
  EXPECT_EQ(f.error(sweepText().substr(0, sweepText().find("variants"))),
            "s.yaml:variants: missing (required) (line 1)");
  std::string no_list = sweepText();
  no_list.replace(no_list.find("trajectories:"),
                  no_list.find("rigs:") - no_list.find("trajectories:"), "trajectories: x\n");
  EXPECT_EQ(f.error(no_list), "s.yaml:trajectories: expected a list (line 3)");
  EXPECT_EQ(f.error("a: [\n"), "s.yaml:line 2: bad YAML: end of sequence flow not found");
}

TEST(SweepFile, LoadFileResolvesSceneNamesFromTheRepository) {
  // A bare scene name is scenes/<name>.yaml above the sweep file: the repository's desk.
  const fs::path dir = esvio::test::scratchDir();
  const std::string text =
      "scenes: [desk]\ntrajectories: [{motion: handheld, duration: 1}]\nrigs: [rpg]\n"
      "noise: [clean]\nseeds: [1]\nvariants: [full]\n";
  const SweepSpec s =
      parseSweepText(text, "x.yaml", (esvio::test::sourceDir() / "tests" / "esvio_sweep").string());
  EXPECT_EQ(fs::path(s.scenes[0].file),
            (esvio::test::sourceDir() / "scenes" / "desk.yaml").lexically_normal());
  EXPECT_EQ(s.name, "x");
  EXPECT_THROW(loadSweepFile((dir / "missing.yaml").string()), esvio::io::InputError);
}

TEST(SweepJobs, OneJobPerCombinationAndOneDatasetPerVariantGroup) {
  Fixture f;
  const SweepPlan p = expandSweep(f.parse(sweepText(
      "", "[clean, default, noisy]", "[full, no_voxel_selection, no_management, no_map_points]")));
  ASSERT_EQ(p.sequences.size(), 1u);
  EXPECT_EQ(p.sequences[0].name, "room-handheld-t3-2s-rpg");
  ASSERT_EQ(p.jobs.size(), 3u * 2u * 4u);
  ASSERT_EQ(p.datasets.size(), 3u * 2u);  // the four variants share one dataset
  std::set<std::string> lines, ids;
  for (const Job& j : p.jobs) {
    lines.insert(j.line());
    ids.insert(j.id());
    EXPECT_EQ(p.datasets[j.dataset].key,
              j.sequence_name + "/" + j.noise_name + "/seed" + std::to_string(j.seed));
  }
  EXPECT_EQ(lines.size(), p.jobs.size());
  EXPECT_EQ(ids.size(), p.jobs.size());
  EXPECT_EQ(p.jobs[0].line(), "sequence=room-handheld-t3-2s-rpg noise=clean seed=1 variant=full");
  EXPECT_EQ(p.jobs[0].id(), "room-handheld-t3-2s-rpg/clean/seed1/full");
  // --job finds every listed line (also with other blanks), and nothing else.
  for (std::size_t i = 0; i < p.jobs.size(); ++i) EXPECT_EQ(findJob(p, p.jobs[i].line()), int(i));
  EXPECT_EQ(findJob(p, "  sequence=room-handheld-t3-2s-rpg   noise=noisy seed=2 variant=full "),
            20);
  EXPECT_THROW(findJob(p, "sequence=room-handheld-t3-2s-rpg noise=loud seed=1 variant=full"),
               std::invalid_argument);
  EXPECT_EQ(findDataset(p, "room-handheld-t3-2s-rpg/default/seed2"), 3);
  // The dataset recipe: the motion is the trajectory seed's, the noise the level's and the seed
  // the job's.
  const DatasetNode& d = p.datasets[3];
  const auto arg = [&](const std::string& flag) { return argAfter(d, flag); };
  EXPECT_EQ(arg("--trajectory-seed"), "3");
  EXPECT_EQ(arg("--seed"), "2");
  EXPECT_EQ(arg("--noise"), "default");
  EXPECT_EQ(arg("--out"), "{out}");
  EXPECT_EQ(d.input, -1);
  // Default plotted job: first variant, first sequence, last noise level, first seed.
  EXPECT_EQ(p.jobs[p.plotted_job].line(),
            "sequence=room-handheld-t3-2s-rpg noise=noisy seed=1 variant=full");
  EXPECT_THROW(expandSweep(f.parse(sweepText("report: {trajectory: {sequence: nope}}\n"))),
               esvio::io::InputError);
  // The warp's spacings reach esvio_sim's command line; a zero one is refused.
  const SweepPlan w = expandSweep(f.parse(
      sweepText("simulation: {interpolation: warp, warp_render_px: 6, warp_sample_px: 0.25}\n")));
  EXPECT_EQ(argAfter(w.datasets.at(0), "--warp-render-px"), "6");
  EXPECT_EQ(argAfter(w.datasets.at(0), "--warp-sample-px"), "0.25");
  EXPECT_NE(f.error(sweepText("simulation: {warp_sample_px: 0}\n")).find("simulation.warp_sample_px"),
            std::string::npos);
  // Straight paths reach it as --warp-straight-paths; curved ones (the default) add nothing.
  auto hasArg = [](const auto& d, const std::string& a) {
    return std::find(d.args.begin(), d.args.end(), a) != d.args.end();
  };
  EXPECT_FALSE(hasArg(w.datasets.at(0), "--warp-straight-paths"));
  const SweepPlan s = expandSweep(f.parse(sweepText("simulation: {warp_paths: straight}\n")));
  EXPECT_TRUE(hasArg(s.datasets.at(0), "--warp-straight-paths"));
  EXPECT_NE(f.error(sweepText("simulation: {warp_paths: bent}\n")).find("simulation.warp_paths"),
            std::string::npos);
  EXPECT_NE(f.error(sweepText("simulation: {interpolation: linear, warp_paths: straight}\n"))
                .find("only with simulation.interpolation: warp"),
            std::string::npos);
}
