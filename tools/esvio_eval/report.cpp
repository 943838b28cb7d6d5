#include "tools/esvio_eval/report.h"

#include <cmath>
#include <cstdio>

namespace esvio::tools {

namespace {

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json statsJson(const eval::ErrorStats& s) {
  return {{"count", s.count}, {"rmse", num(s.rmse)},   {"mean", num(s.mean)},
          {"median", num(s.median)}, {"std", num(s.std)}, {"min", num(s.min)},
          {"max", num(s.max)},   {"sse", num(s.sse)}};
}

}  // namespace

std::string formatTable(const ReportInputs& in, const eval::EvalResult& r) {
  std::string out;
  char line[512];
  auto add = [&](const char* f, auto... args) {
    std::snprintf(line, sizeof line, f, args...);
    out += line;
  };
  add("ground truth   %s (%zu poses)\n", in.gt_path.c_str(), r.n_gt);
  add("estimate       %s (%zu poses)\n", in.est_path.c_str(), r.n_est);
  add("matched poses  %zu of max %zu (max_diff %g s, offset %g s)\n", r.association.size(),
      std::min(r.n_gt, r.n_est), in.options.association.max_diff, in.options.association.offset);
  add("alignment      %s", eval::toString(r.align_method).c_str());
  if (r.align_method == eval::AlignMethod::kSim3) add(", scale %.6f", r.alignment.scale);
  if (r.align_method != eval::AlignMethod::kNone) {
    const double yaw = std::atan2(r.alignment.R_EtoG(1, 0), r.alignment.R_EtoG(0, 0));
    const double angle = eval::rotationAngleDeg(r.alignment.R_EtoG);
    add(", rotation %.3f deg (yaw %.3f deg), translation [%.4f %.4f %.4f] m", angle,
        yaw * 180.0 / M_PI, r.alignment.p_EinG.x(), r.alignment.p_EinG.y(), r.alignment.p_EinG.z());
  }
  add("\n");
  add("gt path length %.3f m (matched poses)\n\n", r.gt_path_length_m);

  add("ATE (%zu poses)       %10s %10s %10s %10s %10s %10s\n", r.ate.trans.count, "rmse", "mean",
      "median", "std", "min", "max");
  const auto& t = r.ate.trans;
  const auto& q = r.ate.rot;
  add("  translation [m]   %10s %10s %10s %10s %10s %10s\n", fmt("%.6f", t.rmse).c_str(),
      fmt("%.6f", t.mean).c_str(), fmt("%.6f", t.median).c_str(), fmt("%.6f", t.std).c_str(),
      fmt("%.6f", t.min).c_str(), fmt("%.6f", t.max).c_str());
  add("  rotation [deg]    %10s %10s %10s %10s %10s %10s\n\n", fmt("%.5f", q.rmse).c_str(),
      fmt("%.5f", q.mean).c_str(), fmt("%.5f", q.median).c_str(), fmt("%.5f", q.std).c_str(),
      fmt("%.5f", q.min).c_str(), fmt("%.5f", q.max).c_str());

  add("RPE (ov_eval segments)    |        translation [m]        |        rotation [deg]\n");
  add("  segment [m]     count   |   median     mean     rmse    |   median     mean     rmse\n");
  for (const auto& s : r.rpe) {
    add("  %9.3f  %10zu   | %8s %8s %8s    | %8s %8s %8s\n", s.length_m, s.trans.count,
        fmt("%.4f", s.trans.median).c_str(), fmt("%.4f", s.trans.mean).c_str(),
        fmt("%.4f", s.trans.rmse).c_str(), fmt("%.4f", s.rot.median).c_str(),
        fmt("%.4f", s.rot.mean).c_str(), fmt("%.4f", s.rot.rmse).c_str());
  }
  return out;
}

nlohmann::json toJson(const ReportInputs& in, const eval::EvalResult& r) {
  nlohmann::json j;
  j["tool"] = "esvio_eval";
  j["gt_file"] = in.gt_path;
  j["est_file"] = in.est_path;
  j["options"] = {{"align", eval::toString(in.options.align)},
                  {"max_diff", in.options.association.max_diff},
                  {"offset", in.options.association.offset},
                  {"segments_m", in.segments_m},
                  {"max_dist_diff", in.options.rpe.max_dist_diff},
                  {"rel_dist_tol", in.options.rpe.rel_dist_tol}};
  j["poses"] = {{"gt", r.n_gt}, {"est", r.n_est}, {"matched", r.association.size()}};
  nlohmann::json R = nlohmann::json::array();
  for (int row = 0; row < 3; ++row)
    R.push_back({r.alignment.R_EtoG(row, 0), r.alignment.R_EtoG(row, 1), r.alignment.R_EtoG(row, 2)});
  j["alignment"] = {{"method", eval::toString(r.align_method)},
                    {"scale", r.alignment.scale},
                    {"R_EtoG", R},
                    {"p_EinG", {r.alignment.p_EinG.x(), r.alignment.p_EinG.y(), r.alignment.p_EinG.z()}}};
  j["gt_path_length_m"] = r.gt_path_length_m;
  j["ate"] = {{"trans_m", statsJson(r.ate.trans)}, {"rot_deg", statsJson(r.ate.rot)}};
  nlohmann::json rpe = nlohmann::json::array();
  for (const auto& s : r.rpe)
    rpe.push_back({{"segment_m", s.length_m},
                   {"count", s.trans.count},
                   {"trans_m", statsJson(s.trans)},
                   {"rot_deg", statsJson(s.rot)}});
  j["rpe"] = rpe;
  return j;
}

}  // namespace esvio::tools
