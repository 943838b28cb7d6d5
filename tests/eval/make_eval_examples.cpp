// Writes examples/gt.tum and examples/est.tum (see example_trajectories.h).
#include <cstdio>
#include <exception>
#include <filesystem>

#include "estimator/io/trajectory_io.h"
#include "tests/eval/example_trajectories.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  try {
    const std::filesystem::path dir = argv[1];
    std::filesystem::create_directories(dir);
    const esvio::test::ExamplePair pair = esvio::test::makeExamplePair();
    esvio::io::writeTumTrajectory((dir / "gt.tum").string(), pair.gt);
    esvio::io::writeTumTrajectory((dir / "est.tum").string(), pair.est);
    std::printf("wrote %zu ground-truth and %zu estimated poses to %s\n", pair.gt.size(),
                pair.est.size(), dir.string().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "esvio_make_eval_examples: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
