#include "tools/common/cli.h"

#include <cstdio>
#include <exception>

#include "tools/common/progress_line.h"

namespace esvio::tools {

namespace {

void printError(const CliOptions& options, const char* what) {
  std::fprintf(stderr, "%s%s: error: %s\n", ProgressLine::anyOpen() ? "\n" : "",
               options.tool.c_str(), what);
}

}  // namespace

int runCli(CLI::App& app, int argc, char** argv, const CliOptions& options,
           const std::function<int()>& body) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    printError(options, e.what());
    return e.get_exit_code() != 0 ? e.get_exit_code() : 2;
  }
  try {
    return body();
  } catch (const std::exception& e) {
    printError(options, e.what());
    return 1;
  }
}

std::string validationErrorAsFlag(const std::string& error,
                                  const std::map<std::string, std::string>& renames) {
  if (error.empty()) return error;
  const std::string field = error.substr(0, error.find(':'));
  const auto it = renames.find(field);
  std::string flag = it != renames.end() ? it->second : field;
  for (char& c : flag)
    if (c == '_') c = '-';
  return "--" + flag + error.substr(field.size());
}

}  // namespace esvio::tools
