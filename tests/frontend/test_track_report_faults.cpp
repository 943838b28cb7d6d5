// esvio_track_report on faulty hand-made datasets: a camera file without events (it crashed in
// the reader), neither camera with events, cameras whose clocks do not overlap.
#include <gtest/gtest.h>

#include "tests/pipeline/hand_dataset.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace th = esvio::test::hand;
namespace tp = esvio::test::pipeline;
namespace fs = std::filesystem;

TEST(TrackReportFaults, EmptyCameraWarnsAndBadClocksAreOneLineErrors) {
  const fs::path dir = test::scratchDir();
  th::HandSpec s;
  s.event_count = {3000, 0};
  const fs::path one = th::writeHandDataset(dir, s, "one");
  // 60 s: a former hang fails instead of hanging.
  tp::ToolResult r =
      tp::runTool("esvio_track_report", {"--dataset", one.string(), "--duration", "0.5"}, dir, 60);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("esvio_track_report: warning: " + (one / "events_right.h5").string() +
                       ": no events at all\n"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("events/s left / right [M]"), std::string::npos) << r.out;

  s.event_count = {0, 0};
  const fs::path none = th::writeHandDataset(dir, s, "none");
  r = tp::runTool("esvio_track_report", {"--dataset", none.string()}, dir, 60);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.substr(r.err.find("esvio_track_report: error: ")),
            "esvio_track_report: error: " + (none / "events_left.h5").string() +
                ": no events, and none in events_right.h5 either: nothing to track\n");

  s.event_count = {300, 300};
  s.events[1] = {1e5, 1e5 + 2};
  const fs::path apart = th::writeHandDataset(dir, s, "apart");
  r = tp::runTool("esvio_track_report", {"--dataset", apart.string()}, dir, 60);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("esvio_track_report: error: " + (apart / "events_right.h5").string() +
                       ": times [100000.0"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("do not overlap events_left.h5's [10.0"), std::string::npos) << r.err;
}
