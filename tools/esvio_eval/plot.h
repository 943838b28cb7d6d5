#pragma once
// Top view (x-y) of ground truth vs aligned estimate, drawn with OpenCV into a PNG buffer.
#include <string>
#include <vector>

#include "estimator/eval/evaluator.h"

namespace esvio::tools {

/// Encoded PNG bytes of the plot (equal-aspect axes, metric ticks, legend, title with the ATE).
std::string renderTopViewPng(const eval::EvalResult& r, const std::string& title_extra);

}  // namespace esvio::tools
