#pragma once
// The frame of every esvio_* tool's main(): parse the command line, run the work, and turn what
// goes wrong into one line on stderr and an exit code. One format for every tool:
//   0  success (also --help, printed by CLI11)
//   1  the work threw (bad input file, bad option value, I/O failure): "<tool>: error: <what>"
//   2+ the command line itself is wrong: "<tool>: error: <CLI11's message>", CLI11's exit code
//      (2 where CLI11 gives none)
// An error line starts on a line of its own: a ProgressLine left open on stderr is ended first.
// Warnings and notes the tools print themselves follow the same shape: "<tool>: warning: ...".
#include <CLI/CLI.hpp>

#include <functional>
#include <map>
#include <string>

namespace esvio::tools {

struct CliOptions {
  std::string tool;  ///< program name: the first word of every error line
};

/// Sets glibc's mmap and trim thresholds (32 MiB, 64 MiB) so that image-sized temporaries
/// allocated and freed every frame stay in the heap instead of being page-faulted in again each
/// time (cli.cpp says what it measured). runCli calls it; a program that embeds the estimator
/// wants the same (or
/// GLIBC_TUNABLES=glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=67108864).
void keepLargeBuffersInTheHeap();

/// Parses argv into `app`, then returns body(). Calls keepLargeBuffersInTheHeap() first. A
/// malformed command line and a std::exception out of body() are each reported as one line "<tool>:
/// error: <what>" on stderr (see above).
int runCli(CLI::App& app, int argc, char** argv, const CliOptions& options,
           const std::function<int()>& body);

/// An Options::validate() message "field_name: reason" as the flag a user typed:
/// "--field-name: reason" (underscores to dashes; `renames` maps fields whose flag differs,
/// e.g. {"batch_events", "batch"}). Empty stays empty.
std::string validationErrorAsFlag(const std::string& error,
                                  const std::map<std::string, std::string>& renames = {});

}  // namespace esvio::tools
