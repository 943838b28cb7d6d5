// One error format for every command-line tool (tools/common/cli.h): a malformed command line
// and a failure of the work each give exactly one line "<tool>: error: <what>" on stderr, nothing
// on stdout, and exit code 2+ (command line) or 1 (work). Every tool is run twice, with an
// unknown flag and with a missing or unusable input; all inputs are below the scratch folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
namespace tp = esvio::test::pipeline;

namespace {

struct Case {
  std::string tool;
  std::vector<std::string> work_error_args;  ///< fail in the work (a missing / bad input)
  std::string work_error_text;               ///< a piece of the expected message
};

void expectOneErrorLine(const tp::ToolResult& r, const std::string& tool, const std::string& what) {
  const std::string head = tool + ": error: ";
  EXPECT_EQ(r.err.rfind(head, 0), 0u) << r.err;
  EXPECT_EQ(tp::countLines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.back(), '\n') << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
}

}  // namespace

TEST(ToolErrors, EveryToolReportsUsageAndWorkErrorsAsOneLine) {
  if (!fs::exists(fs::path(ESVIO_TOOLS_DIR) / "esvio_sim")) GTEST_SKIP() << "tools not built";
  const fs::path dir = esvio::test::scratchDir();
  const std::string missing = (dir / "missing").string();
  const std::string file = esvio::test::writeFile(dir, "a_file", "x\n");
  const std::vector<Case> cases = {
      {"esvio_sim", {"--scene", missing + ".yaml", "--out", (dir / "sim").string()}, missing},
      {"esvio_run", {"--dataset", missing, "--out", (dir / "run.tum").string()}, missing},
      {"esvio_eval", {"--gt", missing + ".txt", "--est", missing + ".txt"}, missing},
      {"esvio_track_report", {"--dataset", missing}, missing},
      {"esvio_sweep", {missing + ".yaml", "--out", dir.string()}, missing},
      {"esvio_noise",
       {"--in", missing, "--noise", "clean", "--out", (dir / "n").string()},
       missing},
      {"esvio_fidelity_report", {"--scene", missing + ".yaml"}, missing},
      {"esvio_noise_report", {"--events", missing}, missing},
      // --out below a regular file: the folder cannot be made.
      {"esvio_make_textures", {"--out", file + "/scene", "--size", "16"}, file},
  };
  int ran = 0;
  for (const Case& c : cases) {
    if (!fs::exists(fs::path(ESVIO_TOOLS_DIR) / c.tool)) {
      ADD_FAILURE() << c.tool << " not built";
      continue;
    }
    SCOPED_TRACE(c.tool);
    std::vector<std::string> usage = c.work_error_args;
    usage.push_back("--no-such-flag");
    const tp::ToolResult u = tp::runTool(c.tool, usage, dir);
    EXPECT_GE(u.exit_code, 2);
    EXPECT_EQ(u.out, "");
    expectOneErrorLine(u, c.tool, "--no-such-flag");
    const tp::ToolResult w = tp::runTool(c.tool, c.work_error_args, dir);
    EXPECT_EQ(w.exit_code, 1);
    expectOneErrorLine(w, c.tool, c.work_error_text);
    ++ran;
  }
  EXPECT_EQ(ran, 9);
  EXPECT_FALSE(fs::exists(dir / "sim"));
  EXPECT_FALSE(fs::exists(dir / "n"));
}
