#include "tools/esvio_fidelity_report/track_fidelity.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "simulator/render/gl_context.h"
#include "simulator/render/renderer.h"

namespace esvio::tools {

frontend::truth::TrackQuality trackRun(const sim::RunRecord& run, const core::RigCalibration& rig,
                                       const render::Scene& scene, const sim::Se3Spline& trajectory,
                                       const frontend::EventFrontendOptions& options) {
  frontend::EventFrontend fe(rig, options);
  frontend::truth::TrackEvaluator eval(rig);
  render::RendererOptions ro;
  ro.supersampling = 1;  // depth at the pixel centre is all the evaluator reads
  render::Renderer renderer(std::make_shared<render::GlContext>(), scene, ro);
  const double td = rig.timeshift_cam_imu;
  const core::EventArray& L = run.events[0];
  const core::EventArray& R = run.events[1];
  if (L.size() == 0) return eval.summary();
  const double t_first = L.t.front(), t_last = std::max(L.t.back(), R.size() ? R.t.back() : 0.0);
  if (options.gyro_prediction) {
    const double a = std::max(trajectory.t0(), t_first + td - 0.05);
    const double b = std::min(trajectory.t1(), t_last + td + 0.05);
    for (double t = a; t <= b; t += 1e-3) fe.feedGyro(t, trajectory.angularVelocity(t));
  }
  // 10 ms batches [ta, tb): every event before tb is handed over before frames up to just below
  // tb are asked for.
  std::size_t l0 = 0, r0 = 0;
  for (double ta = t_first; ta <= t_last; ta += 0.01) {
    const double tb = ta + 0.01;
    const std::size_t l1 = std::lower_bound(L.t.begin() + l0, L.t.end(), tb) - L.t.begin();
    const std::size_t r1 = std::lower_bound(R.t.begin() + r0, R.t.end(), tb) - R.t.begin();
    core::EventArray bl, br;
    for (std::size_t k = l0; k < l1; ++k) bl.push_back(L[k]);
    for (std::size_t k = r0; k < r1; ++k) br.push_back(R[k]);
    l0 = l1;
    r0 = r1;
    for (const frontend::TrackedFrame& f : fe.process(bl, br, std::nextafter(tb, ta))) {
      const double tau = f.t + td;
      if (tau < trajectory.t0() || tau > trajectory.t1()) continue;
      const core::Pose T_ItoW = trajectory.pose(tau);
      const std::array<core::Pose, 2> T_CtoW{T_ItoW * rig.cam[0].T_CtoI,
                                             T_ItoW * rig.cam[1].T_CtoI};
      eval.addFrame(f, T_CtoW, renderer.render(T_CtoW[0], rig.cam[0].model).depth);
    }
  }
  return eval.summary();
}

}  // namespace esvio::tools
