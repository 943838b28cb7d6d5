#include "tools/common/cli.h"

#include <cstdio>
#include <exception>

#include "tools/common/progress_line.h"

namespace esvio::tools {

int runCli(CLI::App& app, int argc, char** argv, const CliOptions& options,
           const std::function<int()>& body) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (options.usage_errors == UsageErrors::kCli11) return app.exit(e);
    std::fprintf(stderr, "%s: error: %s\n", options.tool.c_str(), e.what());
    return e.get_exit_code() != 0 ? e.get_exit_code() : 2;
  }
  try {
    return body();
  } catch (const std::exception& e) {
    const bool newline = options.newline_before_errors || ProgressLine::anyOpen();
    std::fprintf(stderr, "%s%s%s%s\n", newline ? "\n" : "", options.tool.c_str(),
                 options.error_tag.c_str(), e.what());
    return 1;
  }
}

}  // namespace esvio::tools
