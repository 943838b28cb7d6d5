#pragma once
// Summary statistics of a list of scalar errors, with evo's definitions to the letter
// (evo.core.metrics.PE.get_statistic, numpy semantics):
//   rmse   = sqrt(mean(e^2))
//   mean   = mean(e)
//   median = numpy median (mean of the two middle values for an even count)
//   std    = population standard deviation sqrt(mean((e - mean)^2))  (numpy ddof = 0)
//   min, max, sse = sum(e^2)
#include <cstddef>
#include <vector>

namespace esvio::eval {

struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  double sse = 0.0;
};

/// Statistics of `errors`. An empty input gives count = 0 and all fields NaN.
ErrorStats computeStats(const std::vector<double>& errors);

}  // namespace esvio::eval
