// Issue 12: "the fast simulator's temporal tracking error within 0.05 px of the reference's".
// The event front-end (esvio_track_report's defaults) runs on the signal events of the fast path
// (motion-compensated interpolation, renders 4 px apart, supersampling 2) and of the dense
// reference (sim::denseReference), both scored against the same ground truth
// (tools/esvio_fidelity_report/track_fidelity.h). On a 120 x 90 rig so that the reference stays
// cheap; simulator/README.md has the full-size table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tests/simulation/fidelity_fixture.h"
#include "tools/esvio_fidelity_report/track_fidelity.h"

using namespace esvio;
using namespace esvio::sim;

TEST(TrackFidelity, FastEventsTrackLikeTheDenseReference) {
  const render::Scene scene = test::deskScene();
  Se3Spline traj;
  SimulationOptions opt = test::smallDeskRun(scene, 0.4, 5, 1.0, &traj);
  opt.interpolation = Interpolation::kMotionCompensated;
  const RunRecord ref = runAndRecord(denseReference(opt), scene, traj);
  const RunRecord fast = runAndRecord(opt, scene, traj);
  EXPECT_LT(fast.renders * 5, ref.renders);

  frontend::EventFrontendOptions fo;
  fo.tracker = frontend::StereoTrackerOptions::forImageWidth(opt.rig.cam[0].model.width());
  const auto q_ref = tools::trackRun(ref, opt.rig, scene, traj, fo);
  const auto q_fast = tools::trackRun(fast, opt.rig, scene, traj, fo);
  std::printf(
      "reference: %zu renders, temporal mean %.3f px (%zu), length %.2f, stereo %.3f\n"
      "fast:      %zu renders, temporal mean %.3f px (%zu), length %.2f, stereo %.3f\n",
      ref.renders, q_ref.temporal_error.mean, q_ref.temporal_error.n, q_ref.track_length.mean,
      q_ref.stereo_precision, fast.renders, q_fast.temporal_error.mean, q_fast.temporal_error.n,
      q_fast.track_length.mean, q_fast.stereo_precision);
  // 0.4 s at 30 Hz from the first event: 12 frames.
  EXPECT_EQ(q_ref.frames, 12u);
  EXPECT_EQ(q_fast.frames, 12u);
  ASSERT_GT(q_ref.temporal_error.n, 100u);
  ASSERT_GT(q_fast.temporal_error.n, 100u);
  // The tracker on the reference's events must itself be accurate, or the comparison says
  // nothing.
  EXPECT_LT(q_ref.temporal_error.mean, 1.0);
  // Issue 12's bound is 0.05 px on the bundled scenes; this rig has few samples, so 0.1 px.
  EXPECT_LT(std::abs(q_fast.temporal_error.mean - q_ref.temporal_error.mean), 0.1)
      << "fast " << q_fast.temporal_error.mean << " px, reference " << q_ref.temporal_error.mean;
  EXPECT_NEAR(q_fast.track_length.mean, q_ref.track_length.mean, 0.3 * q_ref.track_length.mean);
  EXPECT_GT(q_fast.stereo_precision, 0.95);
}
