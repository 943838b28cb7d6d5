#pragma once
// The frame of every esvio_* tool's main(): parse the command line, run the work, and turn what
// goes wrong into one line on stderr and an exit code:
//   0  success (also --help, printed by CLI11)
//   1  the work threw (bad input file, bad option value, I/O failure): "<tool>: error: <what>"
//   2+ the command line itself is wrong (CLI11's exit code; 2 where CLI11 gives none)
#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace esvio::tools {

/// How a tool reports a malformed command line (a CLI::ParseError other than --help).
enum class UsageErrors {
  kOneLine,  ///< "<tool>: error: <CLI11's message>", like every other error of the tool
  kCli11,    ///< CLI11's own report (CLI::App::exit: the message, then "Run with --help ...")
};

struct CliOptions {
  std::string tool;  ///< program name: the first word of every error line
  UsageErrors usage_errors = UsageErrors::kOneLine;
  /// Between the tool name and the message of an error of the work.
  std::string error_tag = ": error: ";
  /// Start every error of the work on a new line, even when no progress line is open (esvio_sim's
  /// format; otherwise the line break comes only after an unfinished ProgressLine).
  bool newline_before_errors = false;
};

/// Parses argv into `app`, then returns body(). A std::exception out of body() is reported as
/// "<tool><error_tag><what>" on stderr, after ending a progress line left open on stderr, and
/// gives exit code 1.
int runCli(CLI::App& app, int argc, char** argv, const CliOptions& options,
           const std::function<int()>& body);

}  // namespace esvio::tools
