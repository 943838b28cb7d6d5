#include "tools/common/cli.h"

#include <cstdio>
#include <exception>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "tools/common/progress_line.h"

namespace esvio::tools {

namespace {

void printError(const CliOptions& options, const char* what) {
  std::fprintf(stderr, "%s%s: error: %s\n", ProgressLine::anyOpen() ? "\n" : "",
               options.tool.c_str(), what);
}

}  // namespace

void keepLargeBuffersInTheHeap() {
#if defined(__GLIBC__)
  // OpenCV allocates and frees image-sized temporaries in every call (cornerMinEigenVal's
  // derivative and covariance images are 1.2-3.7 MB at VGA). glibc gives the top of the heap
  // back to the system above its trim threshold (128 KiB by default), so every frame
  // page-faulted those buffers in again: on the office (VECtor rig, 640x480, 3 s) esvio_run's
  // tracking took 22 ms per frame median, 8.4 ms with these limits (resident memory 101 -> 102
  // MB). Setting a limit turns off glibc's sliding mmap threshold, so it is set to that
  // threshold's own maximum (32 MiB): at 4 MiB the simulator's larger buffers were mmap'd per
  // use and esvio_sim took 20-30 % longer.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
}

int runCli(CLI::App& app, int argc, char** argv, const CliOptions& options,
           const std::function<int()>& body) {
  keepLargeBuffersInTheHeap();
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
