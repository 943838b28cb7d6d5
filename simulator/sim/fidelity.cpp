#include "simulator/sim/fidelity.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "estimator/core/order_statistics.h"
#include "simulator/events/event_label.h"

namespace esvio::sim {

RunRecord runAndRecord(const SimulationOptions& options, const render::Scene& scene,
                       const Se3Spline& trajectory) {
  RunRecord rec;
  const auto t0 = std::chrono::steady_clock::now();
  Simulation simulation(options, scene, trajectory);
  SimPacket p;
  while (simulation.next(&p)) {
    ++rec.renders;
    for (int i = 0; i < 2; ++i)
      for (size_t k = 0; k < p.events[i].size(); ++k)
        if (p.labels[i][k] == static_cast<uint8_t>(EventLabel::kSignal))
          rec.events[i].push_back(p.events[i][k]);
  }
  rec.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rec;
}

SimulationOptions denseReference(SimulationOptions o) {
  o.interpolation = Interpolation::kLinear;
  o.sampling.max_pixel_motion = 0.1;
  o.sampling.max_log_change = std::min(o.sampling.max_log_change, 0.5);
  o.sampling.max_rate_hz = 1e7;
  o.render.supersampling = 4;
  o.sampling.min_rate_hz = std::max(o.sampling.min_rate_hz, 200.0);
  return o;
}

std::array<CameraFidelity, 2> compareRuns(const RunRecord& fast, const RunRecord& ref,
                                          const core::RigCalibration& rig) {
  std::array<CameraFidelity, 2> out;
  for (int i = 0; i < 2; ++i) {
    const int w = rig.cam[i].model.width(), h = rig.cam[i].model.height();
    const size_t n_px = static_cast<size_t>(w) * h;
    const core::EventArray& a = fast.events[i];
    const core::EventArray& b = ref.events[i];
    CameraFidelity& f = out[i];
    f.n_fast = a.size();
    f.n_ref = b.size();
    f.count_rel = b.empty() ? 0.0 : (double(a.size()) - double(b.size())) / double(b.size());
    // Per pixel and polarity, the times in stream order (the streams are sorted by time).
    auto bucket = [&](const core::EventArray& e) {
      std::vector<std::vector<double>> t(2 * n_px);
      for (size_t k = 0; k < e.size(); ++k)
        t[2 * (static_cast<size_t>(e.y[k]) * w + e.x[k]) + (e.p[k] > 0 ? 1 : 0)].push_back(e.t[k]);
      return t;
    };
    const auto ta = bucket(a), tb = bucket(b);
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    std::vector<double> dt;
    for (size_t px = 0; px < n_px; ++px) {
      const double ca = double(ta[2 * px].size() + ta[2 * px + 1].size());
      const double cb = double(tb[2 * px].size() + tb[2 * px + 1].size());
      sa += ca, sb += cb, saa += ca * ca, sbb += cb * cb, sab += ca * cb;
      for (int pol = 0; pol < 2; ++pol) {
        const auto& x = ta[2 * px + pol];
        const auto& y = tb[2 * px + pol];
        for (size_t k = 0; k < std::min(x.size(), y.size()); ++k)
          dt.push_back(std::abs(x[k] - y[k]));
      }
    }
    const double n = double(n_px);
    const double cov = sab / n - sa / n * sb / n;
    const double va = saa / n - sa / n * sa / n, vb = sbb / n - sb / n * sb / n;
    f.map_corr = va > 0 && vb > 0 ? cov / std::sqrt(va * vb) : 0.0;
    f.matched = dt.size();
    // 0 when nothing matched (f.matched says so).
    f.dt_median = dt.empty() ? 0.0 : core::quantileNearest(dt, 0.5);
    f.dt_p90 = dt.empty() ? 0.0 : core::quantileNearest(dt, 0.9);
  }
  return out;
}

}  // namespace esvio::sim
