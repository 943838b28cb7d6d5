#pragma once
// Text table and JSON of an evaluation result.
#include <string>

#include <nlohmann/json.hpp>

#include "estimator/eval/evaluator.h"

namespace esvio::tools {

struct ReportInputs {
  std::string gt_path, est_path;
  eval::EvalOptions options;
  std::vector<double> segments_m;  ///< segment lengths actually used
};

/// The human-readable table printed to stdout.
std::string formatTable(const ReportInputs& in, const eval::EvalResult& r);

/// Same numbers at full precision (NaN -> null).
nlohmann::json toJson(const ReportInputs& in, const eval::EvalResult& r);

}  // namespace esvio::tools
