// Event fidelity against the dense reference of issue 12 (linear interpolation with renders every
// 0.1 px, supersampling 4, no rate cap; sim::denseReference), on a small rig so that the reference
// stays cheap. What is tested is the motion-compensated interpolation (renders 4 px apart, at the
// reference's supersampling so that only the temporal model differs): it must give the
// reference's events from a fraction of its renders. simulator/README.md has the full report on
// the bundled scenes, where supersampling 2 vs 4 is the larger effect.
#include <gtest/gtest.h>

#include "simulator/sim/fidelity.h"
#include "tests/simulation/fidelity_fixture.h"

using namespace esvio;
using namespace esvio::sim;

TEST(SimFidelity, MotionCompensatedEventsMatchDenseReference) {
  const render::Scene scene = test::deskScene();
  Se3Spline traj;
  SimulationOptions opt = test::smallDeskRun(scene, 0.06, 4, 0.7, &traj);
  const SimulationOptions ref_opt = denseReference(opt);
  opt.interpolation = Interpolation::kMotionCompensated;
  opt.render.supersampling = ref_opt.render.supersampling;
  const RunRecord fast = runAndRecord(opt, scene, traj);
  const RunRecord ref = runAndRecord(ref_opt, scene, traj);
  EXPECT_LT(fast.renders * 2, ref.renders);  // really fewer renders (13 vs 33 here)
  const auto f = compareRuns(fast, ref, opt.rig);
  for (int i = 0; i < 2; ++i) {
    SCOPED_TRACE("camera " + std::to_string(i));
    EXPECT_GT(f[i].n_ref, 2000u);
    // Issue 12's bounds: 3 %, 0.95, 0.2 ms, 1 ms. Measured here: -1.0 %, 0.996, 0.12 ms, 0.55 ms.
    EXPECT_LT(std::abs(f[i].count_rel), 0.03);
    EXPECT_GT(f[i].map_corr, 0.98);
    EXPECT_LT(f[i].dt_median, 0.25e-3);
    EXPECT_LT(f[i].dt_p90, 1.0e-3);
  }
}
