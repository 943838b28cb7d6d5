#pragma once
// Helpers shared by the tests: a private scratch folder per test inside the build tree, and the
// location of the optional third-party reference data.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace esvio::test {

/// A fresh empty folder for the running test: <build>/test_tmp/<suite>.<test>. Unique per test,
/// so ctest -j can run tests in parallel.
inline std::filesystem::path scratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  const std::filesystem::path dir = std::filesystem::path(ESVIO_TEST_TMP_DIR) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes text to a file in the scratch dir and returns its path.
inline std::string writeFile(const std::filesystem::path& dir, const std::string& name,
                             const std::string& text) {
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

/// ../shared/data (third-party recordings); tests that use it call GTEST_SKIP when it is absent.
inline std::filesystem::path sharedData() { return ESVIO_SHARED_DATA_DIR; }
inline bool haveSharedData() { return std::filesystem::exists(sharedData() / "README.md"); }

inline std::filesystem::path sourceDir() { return ESVIO_SOURCE_DIR; }

}  // namespace esvio::test
