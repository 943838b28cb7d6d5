// esvio_eval: absolute and relative trajectory error of an estimate against ground truth.
//
//   esvio_eval --gt GT --est EST [--align se3|sim3|posyaw|none] [--max-dt 0.01] [--offset 0]
//              [--segments 8,16,24] [--json OUT.json] [--plot OUT.png]
//
// Association and ATE follow evo to the letter: `--align se3` gives the numbers of
// `evo_ape tum GT EST -a`, `--align sim3` those of `evo_ape tum GT EST -a --correct_scale`
// (translation part; the rotation ATE is evo's `-r angle_deg`), with --max-dt = --t_max_diff and
// --offset = --t_offset. RPE follows OpenVINS' ov_eval (segments of travelled distance); without
// --segments the lengths are chosen from the path length (eval::defaultSegments).
// Files are read with io::readTrajectory (TUM, or ESIM CSV by extension/content). Bad input exits
// 1 with one line on stderr; outputs are written atomically.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "estimator/eval/evaluator.h"
#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"
#include "estimator/io/trajectory_io.h"
#include "tools/common/cli.h"
#include "tools/common/plot.h"
#include "tools/esvio_eval/report.h"

namespace {

std::string baseName(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace esvio;
  CLI::App app{"ATE / RPE of an estimated trajectory against ground truth (evo / ov_eval rules)",
               "esvio_eval"};
  std::string gt_path, est_path, align_name = "se3", json_path, plot_path;
  double max_dt = 0.01, offset = 0.0, max_dist_diff = 0.5, rel_dist_tol = 0.1;
  std::vector<double> segments;
  app.add_option("--gt", gt_path, "ground-truth trajectory (TUM or ESIM CSV)")->required();
  app.add_option("--est", est_path, "estimated trajectory (TUM or ESIM CSV)")->required();
  app.add_option("--align", align_name,
                 "se3 (evo_ape -a) | sim3 (-a --correct_scale) | posyaw | none")
      ->capture_default_str();
  app.add_option("--max-dt", max_dt, "max |t_gt - t_est| of a match in s (evo --t_max_diff)")
      ->capture_default_str();
  app.add_option("--offset", offset, "s added to the estimate's stamps (evo --t_offset)")
      ->capture_default_str();
  app.add_option("--segments", segments,
                 "RPE segment lengths in m, comma separated "
                 "(default: 8,16,24,32,40 for >= 80 m paths, scaled down "
                 "for shorter ones)")
      ->delimiter(',');
  app.add_option("--max-dist-diff", max_dist_diff,
                 "RPE: max |segment length error| in m (ov_eval: 0.5)")
      ->capture_default_str();
  app.add_option("--rel-dist-tol", rel_dist_tol,
                 "RPE: segment length error also at most this fraction of the length")
      ->capture_default_str();
  app.add_option("--json", json_path, "write all numbers as JSON here");
  app.add_option("--plot", plot_path, "write a top-view PNG plot here");
  return tools::runCli(app, argc, argv, {.tool = "esvio_eval"}, [&] {
    tools::ReportInputs in;
    in.gt_path = gt_path;
    in.est_path = est_path;
    eval::EvalOptions& opt = in.options;
    opt.align = eval::parseAlignMethod(align_name);
    opt.association.max_diff = max_dt;
    opt.association.offset = offset;
    opt.rpe.max_dist_diff = max_dist_diff;
    opt.rpe.rel_dist_tol = rel_dist_tol;
    opt.auto_segments = segments.empty();
    if (!segments.empty()) opt.rpe.segments_m = segments;
    if (const std::string e = opt.validate(); !e.empty())
      throw std::invalid_argument("EvalOptions." + e);

    const core::Trajectory gt = io::readTrajectory(gt_path);
    const core::Trajectory est = io::readTrajectory(est_path);
    if (gt.empty()) throw io::InputError(gt_path, "", "no poses");
    if (est.empty()) throw io::InputError(est_path, "", "no poses");
    const eval::EvalResult r = eval::evaluate(gt, est, opt);
    for (const auto& s : r.rpe) in.segments_m.push_back(s.length_m);

    std::fputs(tools::formatTable(in, r).c_str(), stdout);
    if (!json_path.empty())
      io::writeTextFileAtomically(json_path, tools::toJson(in, r).dump(2) + "\n");
    if (!plot_path.empty())
      io::writeTextFileAtomically(
          plot_path, tools::renderTopViewPng(r, baseName(est_path) + " vs " + baseName(gt_path)));
    return 0;
  });
}
