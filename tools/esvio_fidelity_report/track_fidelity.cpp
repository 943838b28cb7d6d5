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
  // One batch: process() adds each camera's events to its surface up to every frame time. The
  // frames run to the end of the 10 ms window (from the first event) that holds the last event.
  double ta = t_first;
  while (ta + 0.01 <= t_last) ta += 0.01;
  for (const frontend::TrackedFrame& f : fe.process(L, R, std::nextafter(ta + 0.01, ta))) {
    const double tau = f.t + td;
    if (tau < trajectory.t0() || tau > trajectory.t1()) continue;
    const core::Pose T_ItoW = trajectory.pose(tau);
    const std::array<core::Pose, 2> T_CtoW{T_ItoW * rig.cam[0].T_CtoI, T_ItoW * rig.cam[1].T_CtoI};
    eval.addFrame(f, T_CtoW, renderer.render(T_CtoW[0], rig.cam[0].model).depth);
  }
  return eval.summary();
}

}  // namespace esvio::tools
