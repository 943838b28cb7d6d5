// A CI-sized sweep through the built tools: the test room seen by the 160 x 120 rig, 2 s
// hand-held, clean and default noise, the full system and the filter without map points, one
// seed. --list lines run through --job (the round trip GNU parallel and job arrays use), then
// -j 2 runs what is left and writes the report, whose rows, columns and numbers are checked
// against ground truth. Then resume: a job killed mid-run (a half-written folder without its
// completion marker) is redone, the finished ones are not, and results.csv comes out
// byte-identical apart from the wall-clock columns. A second output folder on the same datasets
// (--datasets) makes none; a changed sweep file resumed into the same folder is refused.
#include <gtest/gtest.h>

#include <cmath>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "estimator/core/output_version.h"
#include "estimator/io/calibration_io.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/simulation/sim_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace tp = esvio::test::pipeline;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}

// results.csv as rows of column -> value (no quoted commas in this sweep's values).
std::vector<std::map<std::string, std::string>> readCsv(const fs::path& p) {
  const std::vector<std::string> ls = lines(tp::readAll(p));
  std::vector<std::map<std::string, std::string>> rows;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (!l.empty() && l.back() == ',') f.push_back("");
    return f;
  };
  const std::vector<std::string> header = split(ls.at(0));
  for (std::size_t i = 1; i < ls.size(); ++i) {
    const std::vector<std::string> f = split(ls[i]);
    EXPECT_EQ(f.size(), header.size()) << ls[i];
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < f.size(); ++k) row[header[k]] = f[k];
    rows.push_back(row);
  }
  return rows;
}

// results.csv without the wall-clock columns.
std::string withoutRunTimes(const fs::path& p) {
  std::string out;
  for (const auto& row : readCsv(p)) {
    for (const auto& [k, v] : row)
      if (k != "run_time_s" && k != "eval_time_s") out += k + "=" + v + ";";
    out += "\n";
  }
  return out;
}

double num(const std::map<std::string, std::string>& row, const std::string& key) {
  return std::stod(row.at(key));
}

}  // namespace

TEST(EsvioSweep, CiSweepRunsResumesAndReports) {
  const fs::path dir = test::scratchDir();
  sim::fixture::writeRoomScene(dir);
  io::writeRigCalibration((dir / "small_rig.yaml").string(), sim::fixture::smallRig());
  const std::string sweep_text =
      "name: ci\n"
      "scenes: [{name: room, file: room.yaml}]\n"
      "trajectories: [{motion: handheld, seed: 1, duration: 2}]\n"
      "rigs: [{name: small, file: small_rig.yaml}]\n"
      "noise: [clean, default]\n"
      "seeds: [1]\n"
      "variants: [full, no_map_points]\n"
      "simulation: {interpolation: linear, supersampling: 1, max_render_rate: 400, "
      "min_render_rate: 100}\n"
      // Five clones instead of eleven: tracks of the 2 s run span the window often enough to
      // become map points (~40 per run instead of none).
      "run: {init: groundtruth, config: {msckf.max_clones: 5}}\n";
  const std::string sweep = test::writeFile(dir, "ci.yaml", sweep_text);
  const fs::path out = dir / "out";

  const tp::ToolResult list = tp::runTool("esvio_sweep", {sweep, "--list"}, dir);
  ASSERT_EQ(list.exit_code, 0) << list.err;
  const std::vector<std::string> jobs = lines(list.out);
  ASSERT_EQ(jobs.size(), 4u);
  EXPECT_EQ(jobs[0], "sequence=room-handheld-t1-2s-small noise=clean seed=1 variant=full");
  EXPECT_EQ(jobs[3],
            "sequence=room-handheld-t1-2s-small noise=default seed=1 variant=no_map_points");
  const tp::ToolResult dsl = tp::runTool("esvio_sweep", {sweep, "--list-datasets"}, dir);
  EXPECT_EQ(lines(dsl.out), (std::vector<std::string>{"room-handheld-t1-2s-small/clean/seed1",
                                                      "room-handheld-t1-2s-small/default/seed1"}));

  // Two lines as their own processes, as GNU parallel or a job array would run them (each makes
  // its dataset), then the whole sweep: the two jobs left, on the datasets already made.
  for (const std::string& j : {jobs[0], jobs[3]}) {
    const tp::ToolResult r =
        tp::runTool("esvio_sweep", {sweep, "--out", out.string(), "--job", j, "--quiet"}, dir);
    ASSERT_EQ(r.exit_code, 0) << j << "\n" << r.err;
    EXPECT_EQ(r.out.rfind(j + ": complete, ATE se3 ", 0), 0u) << r.out;
  }
  tp::ToolResult all = tp::runTool("esvio_sweep", {sweep, "--out", out.string(), "-j", "2"}, dir);
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_NE(all.err.find("2 of 4 jobs to run (0 datasets to make)"), std::string::npos) << all.err;
  EXPECT_NE(all.out.find("4 jobs: 4 complete, 0 failed runs, 0 not run"), std::string::npos);

  // results.csv: one row per job, in --list order, numbers against ground truth.
  const std::vector<std::map<std::string, std::string>> rows = readCsv(out / "results.csv");
  ASSERT_EQ(rows.size(), 4u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    SCOPED_TRACE(jobs[i]);
    EXPECT_EQ(r.at("status"), "complete");
    EXPECT_EQ(r.at("exit_code"), "0");
    EXPECT_EQ(r.at("sequence"), "room-handheld-t1-2s-small");
    EXPECT_EQ(r.at("rig"), "small");
    EXPECT_EQ(r.at("noise"), i < 2 ? "clean" : "default");
    EXPECT_EQ(r.at("variant"), i % 2 == 0 ? "full" : "no_map_points");
    // 30 Hz frames of 2 s with the ground-truth start (tests/pipeline, EsvioRun): 59 poses (60
    // with the default noise's timestamp jitter, which moves the first event); the path of the
    // hand-held room trajectory is ~2.5 m. Same bound as that test: the events front-end on
    // 160 x 120 stays within 5 cm; divergence or a broken clock costs > 0.3 m.
    EXPECT_GE(num(r, "poses"), 59);
    EXPECT_LE(num(r, "poses"), 60);
    EXPECT_GT(num(r, "distance_m"), 1.5);
    EXPECT_LT(num(r, "ate_se3_m"), 0.05);
    EXPECT_LT(num(r, "ate_posyaw_m"), 0.05);
    EXPECT_NEAR(num(r, "ate_se3_percent"), 100.0 * num(r, "ate_se3_m") / num(r, "distance_m"),
                1e-3);
    EXPECT_EQ(r.at("map_points"), i % 2 == 0 ? "on" : "off");
    // The datasets: no noise events when clean, some (0.1 Hz shot, 0.05 Hz leak, hot pixels)
    // at default.
    if (i < 2) {
      EXPECT_EQ(num(r, "events_noise_fraction"), 0.0);
    } else {
      EXPECT_GT(num(r, "events_noise_fraction"), 0.0);
    }
    if (i % 2 == 0) {
      // Every registered map point judged, the share within [0, 1], the counts consistent.
      const double total = num(r, "map_points_total");
      EXPECT_GT(total, 0.0);
      EXPECT_EQ(num(r, "purity_evaluated"), total);
      EXPECT_NEAR(num(r, "map_purity"), num(r, "purity_within") / total, 1e-5);
      EXPECT_LE(num(r, "map_size_final"), total);
      EXPECT_EQ(num(r, "noise_evaluated"), total);
      EXPECT_GE(num(r, "noise_born_share"), 0.0);
      EXPECT_LE(num(r, "noise_born_share"), 1.0);
      // Clean data has no noise event for a map point to be born on.
      if (i == 0) {
        EXPECT_EQ(num(r, "noise_share_mean"), 0.0);
      }
      EXPECT_LT(num(r, "purity_median_error_m"), 0.3);
    } else {
      EXPECT_EQ(r.at("map_points_total"), "0");
      EXPECT_EQ(r.at("map_purity"), "");
    }
  }

  // report.md: the Table V layout with both rows and both columns, the row's best cell(s) in
  // bold, the purity table, the plots, the conditions and the command.
  const std::string md = tp::readAll(out / "report.md");
  EXPECT_NE(md.find("| sequence | noise | full | no map points |"), std::string::npos) << md;
  for (const char* noise : {"clean", "default"}) {
    const std::string head = std::string("| room-handheld-t1-2s-small | ") + noise + " | ";
    const std::size_t at = md.find(head);
    ASSERT_NE(at, std::string::npos) << noise;
    const std::string row = md.substr(at, md.find('\n', at) - at);
    EXPECT_EQ(std::count(row.begin(), row.end(), '|'), 5) << row;
    EXPECT_EQ(row.find("failed"), std::string::npos) << row;
    // The bold cells are those whose mean ATE as printed (0.1 mm) is the row's lowest: one, or
    // both when they read the same. The printed values are read from the cells themselves.
    const std::size_t split = row.find(" | ", head.size() + 1);  // end of the full cell
    ASSERT_NE(split, std::string::npos) << row;
    const std::string full_cell = row.substr(head.size(), split - head.size());
    const std::string none_cell = row.substr(split + 3);
    auto shown = [](const std::string& cell) {
      const std::size_t d = cell.find_first_of("0123456789");
      return d == std::string::npos ? -1.0 : std::stod(cell.substr(d));
    };
    const double full = shown(full_cell), none = shown(none_cell);
    ASSERT_GT(full, 0.0) << row;
    ASSERT_GT(none, 0.0) << row;
    EXPECT_EQ(full_cell.find("**") != std::string::npos, full <= none) << row;
    EXPECT_EQ(none_cell.find("**") != std::string::npos, none <= full) << row;
    // The CSV's means agree with the printed cells.
    const int i = noise == std::string("clean") ? 0 : 2;
    EXPECT_NEAR(num(rows[i], "ate_se3_m"), full, 0.6e-4) << row;
    EXPECT_NEAR(num(rows[i + 1], "ate_se3_m"), none, 0.6e-4) << row;
  }
  EXPECT_NE(md.find("| sequence | noise | events from noise | full |"), std::string::npos);
  EXPECT_NE(md.find("on a surface ("), std::string::npos);
  EXPECT_NE(md.find("esvio_sweep " + sweep + " --out " + out.string() + " -j 2"),
            std::string::npos);
  EXPECT_NE(
      md.find("| room-handheld-t1-2s-small | room.yaml | handheld | 1 | 2 s | small | 160 x 120 |"),
      std::string::npos);
  for (const char* png : {"ate_vs_noise-room-handheld-t1-2s-small.png",
                          "purity_vs_noise-room-handheld-t1-2s-small.png",
                          "trajectory-room-handheld-t1-2s-small-default-seed1-full.png"}) {
    EXPECT_NE(md.find(std::string("](") + png + ")"), std::string::npos) << png;
    EXPECT_EQ(tp::readAll(out / png).substr(1, 3), "PNG") << png;
  }

  // Resume: job 3 was killed during esvio_run (a half-written folder, no completion marker). It
  // is redone; the finished jobs are not, and nothing else is simulated.
  const std::string before = withoutRunTimes(out / "results.csv");
  const fs::path j0 = out / "jobs" / "room-handheld-t1-2s-small" / "clean" / "seed1" / "full";
  const fs::path j3 =
      out / "jobs" / "room-handheld-t1-2s-small" / "default" / "seed1" / "no_map_points";
  const auto t0 = fs::last_write_time(j0 / "result.json");
  const std::string ds_marker =
      tp::readAll(out / "datasets" / "room-handheld-t1-2s-small" / "default" / "seed1" / "done");
  fs::remove_all(j3);
  fs::create_directories(j3 / "run");
  std::ofstream(j3 / "run" / "trajectory.txt") << "half a line";
  all = tp::runTool("esvio_sweep", {sweep, "--out", out.string(), "-j", "2"}, dir);
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_NE(all.err.find("1 of 4 jobs to run (0 datasets to make)"), std::string::npos) << all.err;
  EXPECT_EQ(fs::last_write_time(j0 / "result.json"), t0);
  EXPECT_TRUE(fs::exists(j3 / "done"));
  EXPECT_NE(tp::readAll(j3 / "run" / "trajectory.txt"), "half a line");
  // Determinism: the redone jobs give the same rows, bit for bit, but for the wall-clock ones.
  EXPECT_EQ(withoutRunTimes(out / "results.csv"), before);
  EXPECT_EQ(
      tp::readAll(out / "datasets" / "room-handheld-t1-2s-small" / "default" / "seed1" / "done"),
      ds_marker);

  // --datasets: another output folder on the same datasets makes none and gives the same row.
  {
    const fs::path out2 = dir / "out2";
    const tp::ToolResult r = tp::runTool("esvio_sweep",
                                         {sweep, "--out", out2.string(), "--datasets",
                                          (out / "datasets").string(), "--job", jobs[1], "--quiet"},
                                         dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_FALSE(fs::exists(out2 / "datasets"));
    EXPECT_EQ(tp::readAll(out2 / "jobs" / "room-handheld-t1-2s-small" / "clean" / "seed1" /
                          "no_map_points" / "run" / "trajectory.txt"),
              tp::readAll(out / "jobs" / "room-handheld-t1-2s-small" / "clean" / "seed1" /
                          "no_map_points" / "run" / "trajectory.txt"));
  }

  // --report alone rewrites the report from the finished jobs.
  fs::remove(out / "report.md");
  const tp::ToolResult rep =
      tp::runTool("esvio_sweep", {sweep, "--out", out.string(), "--report"}, dir);
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  EXPECT_TRUE(fs::exists(out / "report.md"));

  // A folder made by another simulator output version (core/output_version.h: a default that
  // changes esvio_sim's files changed since): every marker holds the old version; refused in
  // one line, nothing reused.
  {
    const std::string now =
        "simulator output version " + std::string(core::kSimulatorOutputVersion) + "\n";
    std::map<fs::path, std::string> markers;
    for (const auto& e : fs::recursive_directory_iterator(out))
      if (e.path().filename() == "done") markers[e.path()] = tp::readAll(e.path());
    ASSERT_GE(markers.size(), 5u);  // 4 jobs and their dataset(s)
    for (const auto& [path, text] : markers) {
      ASSERT_NE(text.find(now), std::string::npos) << path << "\n" << text;
      std::string older = text;
      older.replace(older.find(now), now.size(), "simulator output version 2000-01-01.1\n");
      std::ofstream(path) << older;
    }
    const tp::ToolResult stale =
        tp::runTool("esvio_sweep", {sweep, "--out", out.string(), "-j", "2"}, dir);
    EXPECT_EQ(stale.exit_code, 1);
    EXPECT_EQ(tp::countLines(stale.err), 1) << stale.err;
    EXPECT_NE(stale.err.find("output version"), std::string::npos) << stale.err;
    for (const auto& [path, text] : markers) std::ofstream(path) << text;
  }

  // A changed sweep file resumed into the same folder: refused, one line, nothing rerun.
  test::writeFile(dir, "ci.yaml", sweep_text + "evaluation: {purity_abs_m: 0.05}\n");
  const tp::ToolResult changed =
      tp::runTool("esvio_sweep", {sweep, "--out", out.string(), "-j", "2"}, dir);
  EXPECT_EQ(changed.exit_code, 1);
  EXPECT_EQ(tp::countLines(changed.err), 1) << changed.err;
  EXPECT_NE(changed.err.find("was made from another sweep definition"), std::string::npos)
      << changed.err;
  // A line that is no job of the sweep.
  const tp::ToolResult bad = tp::runTool(
      "esvio_sweep",
      {sweep, "--out", out.string(), "--job", "sequence=x noise=clean seed=1 variant=full"}, dir);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("is no job of"), std::string::npos) << bad.err;
}

TEST(EsvioSweep, CommandLineErrorsAreOneLine) {
  const fs::path dir = test::scratchDir();
  test::writeFile(dir, "room.yaml", "name: room\nmeshes: []\n");
  const std::string sweep = test::writeFile(
      dir, "s.yaml",
      "scenes: [{name: room, file: room.yaml}]\ntrajectories: [{motion: handheld, duration: 1}]\n"
      "rigs: [rpg]\nnoise: [clean]\nseeds: [1]\nvariants: [full]\nsimulation: {supersampling: "
      "0}\n");
  tp::ToolResult r = tp::runTool("esvio_sweep", {sweep, "--list"}, dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "esvio_sweep: error: " + sweep +
                       ":simulation.supersampling: must be in [1, 8] (line 7)\n");
  const std::string good = test::writeFile(
      dir, "good.yaml", tp::readAll(sweep).substr(0, tp::readAll(sweep).find("simulation")));
  const std::string line = "sequence=room-handheld-t1-1s-rpg noise=clean seed=1 variant=full";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{good, "--job", line}, "esvio_sweep: error: --out: required (the sweep's output folder)\n"},
      {{good, "--list", "--job", line},
       "esvio_sweep: error: --list, --list-datasets, --job, --dataset and --report exclude each "
       "other\n"},
      {{good, "--out", (dir / "o").string(), "-j", "0"},
       "esvio_sweep: error: -j: must be >= 1, got 0\n"},
      {{good, "--out", (dir / "no" / "o").string(), "--report"},
       "esvio_sweep: error: --out: folder '" + (dir / "no").string() + "' does not exist\n"},
      {{(dir / "missing.yaml").string(), "--list"},
       "esvio_sweep: error: " + (dir / "missing.yaml").string() + ": cannot open sweep file\n"},
      {{good, "--out", (dir / "o").string(), "--dataset", "x/clean/seed1"},
       "esvio_sweep: error: --dataset: 'x/clean/seed1' is no dataset of " + good +
           " (esvio_sweep " + good + " --list-datasets prints them)\n"}};
  for (const auto& [args, want] : cases) {
    r = tp::runTool("esvio_sweep", args, dir);
    EXPECT_EQ(r.exit_code, 1) << want;
    EXPECT_EQ(r.err, want);
  }
  EXPECT_GE(tp::runTool("esvio_sweep", {good, "--lst"}, dir).exit_code, 2);  // CLI11's code
  // Nothing ran: no dataset was made.
  EXPECT_FALSE(fs::exists(dir / "o" / "datasets"));
}
