// The one options table (estimator/pipeline/options_table.h): every field of every Options struct
// is declared, the keys that had drifted out of the config are settable, and the key list in
// estimator/pipeline/README.md is the table.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>

#include "estimator/io/input_error.h"
#include "estimator/pipeline/aggregate_fields.h"
#include "estimator/pipeline/options_table.h"
#include "estimator/pipeline/pipeline_config.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
using namespace esvio::pipeline;
namespace test = esvio::test;

namespace {

struct Probe {
  int a;
  double b = 2.0;
  std::string c;
  msckf::KeyframeOptions nested;  // a nested struct is one field
  msckf::Compression e;
  bool f = false;
};
static_assert(aggregateFieldCount<Probe>() == 6);
static_assert(aggregateFieldCount<msckf::KeyframeOptions>() == 2);
static_assert(aggregateFieldCount<RunnerOptions>() == 3);

using esvio::test::pipeline::configError;

}  // namespace

// Adding a field to any Options struct of the tree without declaring it in options_table.cpp
// (as a key, a nested struct or an exclusion with its reason) makes `fields` one larger than
// `declared` for that struct: this test then fails and names the struct.
TEST(OptionsTable, EveryFieldOfEveryOptionsStructIsDeclared) {
  std::set<std::string> names;
  for (const OptionStructCoverage& c : optionCoverage()) {
    EXPECT_EQ(c.declared, c.fields)
        << c.name << " (keys " << (c.prefix.empty() ? "at the top level" : c.prefix + ".*")
        << ") has " << c.fields << " fields, the options table declares " << c.declared
        << ": give the new field a key in estimator/pipeline/options_table.cpp";
    EXPECT_EQ(c.duplicates, 0u) << c.name << ": a field declared twice";
    names.insert(c.name);
  }
  // The whole tree: the pipeline's, the runner's, and every nested struct.
  EXPECT_EQ(names, (std::set<std::string>{"PipelineOptions",
                                          "RunnerOptions",
                                          "GroundTruthInitOptions",
                                          "EventFrontendOptions",
                                          "TimeSurfaceOptions",
                                          "StereoTrackerOptions",
                                          "MsckfOptions",
                                          "StateOptions",
                                          "PropagatorOptions",
                                          "UpdaterOptions",
                                          "TriangulatorOptions",
                                          "KeyframeOptions",
                                          "InitializerOptions",
                                          "DynamicInitializerOptions",
                                          "PriorStds",
                                          "MapPointOptions",
                                          "VoxelMapOptions",
                                          "SelectionOptions",
                                          "ManagementOptions",
                                          "FaultOptions"}));
  // The counter on a real struct holding a nested non-Options struct (core::ImuNoise noise,
  // max_extrapolation, buffer_keep, max_gap); Probe above checks it on every kind of field.
  std::map<std::string, std::size_t> fields;
  for (const OptionStructCoverage& c : optionCoverage()) fields[c.name] = c.fields;
  EXPECT_EQ(fields["PropagatorOptions"], 4u);
  // What is not a key, and why.
  ASSERT_EQ(optionExclusions().size(), 1u);
  EXPECT_EQ(optionExclusions()[0].first, "msckf.propagator.noise");
  std::size_t declared = 0;
  for (const OptionStructCoverage& c : optionCoverage()) declared += c.declared;
  // Every declaration is a key, a nested struct (one per struct but the two roots) or an
  // exclusion.
  EXPECT_EQ(declared, optionTable().size() + (optionCoverage().size() - 2) + 1);
}

// The options that esvio_run could not set before the one table (issue 17): msckf.state.fej,
// updater.threads / compression, tracker.klt_error_ratio / stereo_error_ratio /
// stereo_depth_change (settable only in esvio_track_report), propagator.max_gap and
// map_points.keep_history.
TEST(OptionsTable, TheOptionsThatHadNoKeyAreSettable) {
  PipelineOptions o;
  RunnerOptions r;
  applyConfigText(
      "frontend:\n  tracker: {klt_error_ratio: 3.5, stereo_error_ratio: 2.5, "
      "stereo_depth_change: 0.25}\n"
      "msckf:\n  state: {fej: true}\n  propagator: {max_gap: 0.3}\n"
      "  updater: {threads: 2, compression: qr}\n  map_points: {keep_history: true}\n",
      "opts.yaml", &o, &r);
  EXPECT_EQ(o.frontend.tracker.klt_error_ratio, 3.5);
  EXPECT_EQ(o.frontend.tracker.stereo_error_ratio, 2.5);
  EXPECT_EQ(o.frontend.tracker.stereo_depth_change, 0.25);
  EXPECT_TRUE(o.msckf.state.fej);
  EXPECT_EQ(o.msckf.propagator.max_gap, 0.3);
  EXPECT_EQ(o.msckf.updater.threads, 2);
  EXPECT_EQ(o.msckf.updater.compression, msckf::Compression::kQr);
  EXPECT_TRUE(o.msckf.map_points.keep_history);
  EXPECT_EQ(o.validate(), "");
  EXPECT_EQ(configError("msckf: {updater: {compression: householder}}\n"),
            "opts.yaml:msckf.updater.compression: expected information or qr, got 'householder' "
            "(line 1)");
  // A non-finite number is refused by the table, not left to validate().
  EXPECT_EQ(configError("frontend:\n  frame_rate: .nan\n"),
            "opts.yaml:frontend.frame_rate: expected a finite number, got '.nan' (line 2)");
  EXPECT_EQ(configError("runner: {max_duration: inf}\n"),
            "opts.yaml:runner.max_duration: expected a finite number, got 'inf' (line 1)");
}

TEST(OptionsTable, SetOptionAndEveryValueReadsBack) {
  PipelineOptions o;
  RunnerOptions r;
  EXPECT_EQ(setOption("msckf.updater.threads", "3", &o, &r), "");
  EXPECT_EQ(o.msckf.updater.threads, 3);
  EXPECT_EQ(setOption("msckf.updater.threads", "3.0", &o, &r), "expected an integer, got '3.0'");
  EXPECT_EQ(setOption("msckf.updater", "3", &o, &r), "unknown key");
  EXPECT_EQ(setOption("runner.event_window", "0.02", &o, nullptr), "unknown key");
  EXPECT_EQ(setOption("runner.event_window", "0.02", &o, &r), "");
  EXPECT_EQ(r.event_window, 0.02);
  EXPECT_TRUE(isOptionGroup("msckf.updater"));
  EXPECT_FALSE(isOptionGroup("msckf.updater.threads"));
  // get() -> set() -> get() is the identity for every key, on values off the defaults too.
  o.frontend.tracker.min_distance = 0.1 + 0.2;  // not a short decimal
  o.msckf.initializer.mode = msckf::InitMode::kDynamic;
  for (const OptionSpec& spec : optionTable()) {
    PipelineOptions o2;
    RunnerOptions r2;
    const std::string text = spec.get(o, r);
    EXPECT_EQ(spec.set(&o2, &r2, text), "") << spec.key << " = " << text;
    EXPECT_EQ(spec.get(o2, r2), text) << spec.key;
  }
  EXPECT_GE(optionTable().size(), 140u);  // 132 keys before issue 17, + 8
}

// The key list of estimator/pipeline/README.md is generated from the table: a key added, removed
// or with a changed default fails here until the README is updated.
TEST(OptionsTable, ReadmeListsEveryKeyAsTheTableDoes) {
  const std::string path = (test::sourceDir() / "estimator" / "pipeline" / "README.md").string();
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  const std::string begin = "<!-- options table: begin (generated by optionsMarkdown()) -->\n";
  const std::string end = "<!-- options table: end -->";
  const std::size_t a = text.find(begin), b = text.find(end);
  ASSERT_NE(a, std::string::npos) << path << " has no '" << begin << "'";
  ASSERT_NE(b, std::string::npos) << path << " has no '" << end << "'";
  const std::string listed = text.substr(a + begin.size(), b - a - begin.size());
  const std::string expected = optionsMarkdown();
  if (listed != expected) {
    const auto fresh = test::scratchDir() / "options_table.md";
    std::ofstream(fresh) << expected;
    ADD_FAILURE() << path << ": the key table differs from optionsMarkdown(); the current one is "
                  << fresh.string() << " (paste it between the two markers)";
  }
}
