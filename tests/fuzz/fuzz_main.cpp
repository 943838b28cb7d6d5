// libFuzzer entry of one target (ESVIO_FUZZ_TARGET, set per binary by CMake). Inputs are written
// to a folder of this process only, so several fuzzers (or -jobs) can run side by side.
#include <unistd.h>

#include <filesystem>
#include <string>

#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
#if defined(ESVIO_FUZZ_PIPELINE)
  static const esvio::fuzz::Target& t =
      esvio::fuzz::target(esvio::fuzz::pipelineTargets(), ESVIO_FUZZ_TARGET);
#elif defined(ESVIO_FUZZ_SIM)
  static const esvio::fuzz::Target& t =
      esvio::fuzz::target(esvio::fuzz::simTargets(), ESVIO_FUZZ_TARGET);
#else
  static const esvio::fuzz::Target& t =
      esvio::fuzz::target(esvio::fuzz::ioTargets(), ESVIO_FUZZ_TARGET);
#endif
  static const std::filesystem::path dir = [] {
    const auto d =
        std::filesystem::temp_directory_path() /
        ("esvio_fuzz_" + std::string(ESVIO_FUZZ_TARGET) + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  esvio::fuzz::runOne(t, dir, data, size);
  return 0;
}
