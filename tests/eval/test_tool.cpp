// Runs the built esvio_eval binary: its JSON must carry exactly the library's numbers, and bad
// input must exit non-zero with a single line on stderr.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "estimator/eval/evaluator.h"
#include "estimator/io/trajectory_io.h"
#include "tests/test_util.h"

namespace esvio::eval {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

fs::path toolPath() {
#ifdef ESVIO_EVAL_TOOL
  return ESVIO_EVAL_TOOL;
#else
  return fs::path(ESVIO_TOOLS_DIR) / "esvio_eval";
#endif
}

ToolRun runTool(const fs::path& dir, const std::string& args) {
  // (Appending instead of "'" + std::string: GCC 12 -Wrestrict false positive on the latter.)
  std::string cmd;
  cmd.append("'").append(toolPath().string()).append("' ").append(args);
  cmd.append(" > '").append((dir / "stdout.txt").string()).append("'");
  cmd.append(" 2> '").append((dir / "stderr.txt").string()).append("'");
  const int status = std::system(cmd.c_str());
  ToolRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(dir / "stdout.txt");
  r.err = slurp(dir / "stderr.txt");
  return r;
}

std::string q(const fs::path& p) {
  std::string s;
  s.append("'").append(p.string()).append("'");
  return s;
}

void expectStats(const nlohmann::json& j, const ErrorStats& s) {
  EXPECT_EQ(j.at("count").get<std::size_t>(), s.count);
  // JSON carries doubles at full (round-trip) precision: equality, not tolerance.
  EXPECT_EQ(j.at("rmse").get<double>(), s.rmse);
  EXPECT_EQ(j.at("mean").get<double>(), s.mean);
  EXPECT_EQ(j.at("median").get<double>(), s.median);
  EXPECT_EQ(j.at("std").get<double>(), s.std);
  EXPECT_EQ(j.at("min").get<double>(), s.min);
  EXPECT_EQ(j.at("max").get<double>(), s.max);
}

class Tool : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(toolPath())) GTEST_SKIP() << toolPath() << " not built";
    dir_ = test::scratchDir();
    gt_ = test::sourceDir() / "examples" / "gt.tum";
    est_ = test::sourceDir() / "examples" / "est.tum";
  }
  fs::path dir_, gt_, est_;
};

TEST_F(Tool, JsonEqualsLibraryOnExamplePair) {
  for (const std::string align : {"se3", "sim3", "posyaw"}) {
    SCOPED_TRACE(align);
    const fs::path json = dir_ / ("out_" + align + ".json");
    const fs::path png = dir_ / ("out_" + align + ".png");
    const ToolRun run = runTool(dir_, "--gt " + q(gt_) + " --est " + q(est_) + " --align " + align +
                                      " --json " + q(json) + " --plot " + q(png));
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_NE(run.out.find("matched poses"), std::string::npos);
    const nlohmann::json j = nlohmann::json::parse(slurp(json));

    EvalOptions opt;
    opt.align = parseAlignMethod(align);
    opt.auto_segments = true;  // the tool's default without --segments
    const EvalResult r = evaluate(io::readTrajectory(gt_.string()),
                                  io::readTrajectory(est_.string()), opt);
    EXPECT_EQ(j["poses"]["matched"].get<std::size_t>(), r.association.size());
    EXPECT_EQ(j["poses"]["gt"].get<std::size_t>(), r.n_gt);
    EXPECT_EQ(j["poses"]["est"].get<std::size_t>(), r.n_est);
    EXPECT_EQ(j["alignment"]["scale"].get<double>(), r.alignment.scale);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(j["alignment"]["p_EinG"][a].get<double>(), r.alignment.p_EinG(a));
    expectStats(j["ate"]["trans_m"], r.ate.trans);
    expectStats(j["ate"]["rot_deg"], r.ate.rot);
    ASSERT_EQ(j["rpe"].size(), r.rpe.size());
    for (std::size_t i = 0; i < r.rpe.size(); ++i) {
      EXPECT_EQ(j["rpe"][i]["segment_m"].get<double>(), r.rpe[i].length_m);
      expectStats(j["rpe"][i]["trans_m"], r.rpe[i].trans);
      expectStats(j["rpe"][i]["rot_deg"], r.rpe[i].rot);
    }
    // A real PNG (signature) of a plausible size, and no temporary files left behind.
    const std::string bytes = slurp(png);
    ASSERT_GT(bytes.size(), 10000u);
    EXPECT_EQ(bytes.substr(1, 3), "PNG");
  }
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(Tool, SegmentsOffsetAndMaxDtAreForwarded) {
  const fs::path json = dir_ / "out.json";
  const ToolRun run = runTool(dir_, "--gt " + q(gt_) + " --est " + q(est_) +
                                    " --segments 1,2.5 --offset -0.004 --max-dt 0.002 --json " + q(json));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  EvalOptions opt;
  opt.association.offset = -0.004;
  opt.association.max_diff = 0.002;
  opt.rpe.segments_m = {1.0, 2.5};
  const EvalResult r = evaluate(io::readTrajectory(gt_.string()), io::readTrajectory(est_.string()), opt);
  EXPECT_EQ(j["poses"]["matched"].get<std::size_t>(), r.association.size());
  ASSERT_EQ(j["rpe"].size(), 2u);
  EXPECT_EQ(j["rpe"][1]["segment_m"].get<double>(), 2.5);
  expectStats(j["ate"]["trans_m"], r.ate.trans);
}

TEST_F(Tool, BadInputsExitNonZeroWithOneLine) {
  const std::string good_gt = slurp(gt_);
  const auto malformed = test::writeFile(dir_, "bad.tum", "# t x y z qx qy qz qw\n1.0 0 0 0 0 0 0 1\n2.0 0 0 abc 0 0 0 1\n");
  std::string late;  // the example estimate shifted by 1000 s: no overlap
  {
    std::istringstream in(slurp(est_));
    std::string line;
    std::ostringstream out;
    out.precision(17);
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      double t;
      ls >> t;
      std::string rest;
      std::getline(ls, rest);
      out << t + 1000.0 << rest << "\n";
    }
    late = test::writeFile(dir_, "late.tum", out.str());
  }
  const auto two = test::writeFile(dir_, "two.tum",
                                   "1700000010.0 0 0 0 0 0 0 1\n1700000010.5 1 0 0 0 0 0 1\n");
  const struct {
    std::string args, expect;
  } cases[] = {
      {"--gt " + q(dir_ / "missing.tum") + " --est " + q(est_), "missing.tum"},
      {"--gt " + q(gt_) + " --est " + q(malformed), "bad.tum:3"},
      {"--gt " + q(gt_) + " --est " + q(late), "no matching timestamps"},
      {"--gt " + q(gt_) + " --est " + q(two), "only 2 matching timestamps"},
      {"--gt " + q(gt_) + " --est " + q(est_) + " --align affine", "affine"},
      {"--gt " + q(gt_) + " --est " + q(est_) + " --segments 8,-1", "segments"},
      {"--gt " + q(gt_), "--est"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const fs::path json = dir_ / "never.json";
    const ToolRun run = runTool(dir_, c.args + " --json " + q(json));
    EXPECT_NE(run.exit_code, 0);
    EXPECT_NE(run.err.find(c.expect), std::string::npos) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_FALSE(fs::exists(json));
  }
}

}  // namespace
}  // namespace esvio::eval
