// Event fidelity against the dense reference of issue 12 (linear interpolation with renders every
// 0.1 px, supersampling 4, no rate cap; sim::denseReference), on a small rig so that the reference
// stays cheap. What is tested is the motion-compensated interpolation (at the reference's
// supersampling so that only the temporal model differs): it must give the reference's events
// from a fraction of its renders. simulator/README.md has the full report on
// the bundled scenes, where supersampling 2 vs 4 is the larger effect.
#include <gtest/gtest.h>

#include <cstdio>

#include "simulator/sim/fidelity.h"
#include "tests/simulation/fidelity_fixture.h"

using namespace esvio;
using namespace esvio::sim;

// Two settings: renders 4 px apart and at least every 5 ms (the temporal model, held to the
// issue's bounds), and the defaults (12 px along curved paths, samples 0.33 px apart, at least
// every 20 ms: cheaper, and on this small,
// slowly moving rig the 20 ms floor is what sets the render times, so the looser bounds the issue
// allows for a small rig).
TEST(SimFidelity, MotionCompensatedEventsMatchDenseReference) {
  const render::Scene scene = test::deskScene();
  Se3Spline traj;
  SimulationOptions opt = test::smallDeskRun(scene, 0.06, 4, 0.7, &traj);
  const SimulationOptions ref_opt = denseReference(opt);
  opt.interpolation = Interpolation::kMotionCompensated;
  opt.render.supersampling = ref_opt.render.supersampling;
  const RunRecord ref = runAndRecord(ref_opt, scene, traj);
  struct Case {
    double render_px, min_rate_hz, median, p90;
  };
  // Measured (2026-12-25 (night), curved paths, camera 0 / 1, both runs with the default
  // 0.75 px texture footprint and warped samples 0.33 px apart): 4 px / 200 Hz: -0.2 / -0.4 %,
  // 0.999 / 0.998, 0.096 / 0.102 ms, 0.37 / 0.38 ms, 12 renders; defaults (a 50 Hz floor):
  // -2.0 / -2.1 %, 0.990 / 0.990, 0.367 / 0.339 ms, 1.39 / 1.21 ms, 3 renders; the reference 71.
  // (Samples 0.25 px apart: 0.317 / 0.296 ms for the defaults; straight paths, later on
  // 2026-12-25: 0.10 / 0.10 and 0.33 / 0.31 ms.) This rig moves
  // slowly in pixels, so the floor sets its render times and its error (on the bundled scenes the
  // defaults meet the bounds: simulator/README.md). (Earlier on 2026-12-25, 0.5 px
  // footprint and a 100 Hz floor: defaults -1.2 %, 0.995, 0.25 ms, 0.96 ms, 6 renders;
  // 2026-12-24, textures filtered per supersample, samples 0.5 px apart: 4 px / 200 Hz -0.7 %,
  // 0.997, 0.13 ms, 0.55 ms and defaults -2.2 %, 0.990, 0.32 ms, 1.41 ms.)
  for (const Case c : {Case{4.0, 200.0, 0.2e-3, 1.0e-3},
                       Case{0.0, 0.0, 0.5e-3, 2.0e-3}}) {
    SCOPED_TRACE("render px " + std::to_string(c.render_px) + ", min rate " +
                 std::to_string(c.min_rate_hz));
    opt.mc_render_pixel_motion = c.render_px;
    opt.mc_min_rate_hz = c.min_rate_hz;
    const RunRecord fast = runAndRecord(opt, scene, traj);
    EXPECT_LT(fast.renders * 4, ref.renders);  // really fewer renders
    const auto f = compareRuns(fast, ref, opt.rig);
    for (int i = 0; i < 2; ++i) {
      std::printf(
          "render px %g, min rate %g, camera %d: %+.2f %%, corr %.4f, dt median %.3f ms, "
          "p90 %.3f ms, %zu renders (reference %zu)\n",
          c.render_px, c.min_rate_hz, i, 100.0 * f[i].count_rel, f[i].map_corr,
          1e3 * f[i].dt_median, 1e3 * f[i].dt_p90, fast.renders, ref.renders);
      SCOPED_TRACE("camera " + std::to_string(i));
      EXPECT_GT(f[i].n_ref, 2000u);
      // Issue 12's bounds: 3 %, 0.95, 0.2 ms, 1 ms.
      EXPECT_LT(std::abs(f[i].count_rel), 0.03);
      EXPECT_GT(f[i].map_corr, 0.98);
      EXPECT_LT(f[i].dt_median, c.median);
      EXPECT_LT(f[i].dt_p90, c.p90);
    }
  }
}
