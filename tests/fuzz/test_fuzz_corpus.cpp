// Replays the fuzz corpus (tests/fuzz/corpus/<target>/: seeds and the inputs the fuzzers found)
// through every target in an ordinary build: no clang needed, and a fixed reader stays fixed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "tests/fuzz/fuzz_targets.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

TEST(FuzzCorpus, EveryInputEndsNormallyOrWithAnInputError) {
  const fs::path dir = esvio::test::scratchDir();
  const fs::path corpus = esvio::test::sourceDir() / "tests" / "fuzz" / "corpus";
  std::size_t total = 0;
  for (const esvio::fuzz::Target& t : esvio::fuzz::targets()) {
    const fs::path folder = corpus / t.name;
    ASSERT_TRUE(fs::is_directory(folder)) << folder;
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(folder)) {
      std::ifstream in(e.path(), std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), {});
      SCOPED_TRACE(e.path().string());
      // runOne aborts on anything but success or an InputError: the test then crashes.
      esvio::fuzz::runOne(t, dir, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
      ++n;
    }
    EXPECT_GE(n, 3u) << t.name << ": a seed corpus of at least three files";
    total += n;
  }
  std::printf("[fuzz corpus] %zu inputs over %zu targets\n", total, esvio::fuzz::targets().size());
}

// The described-file seeds of dsec_h5 must reach the reading, not stop at the first check: the
// two plausible ones open and read without an error.
TEST(FuzzCorpus, DsecH5PlausibleSeedsReadWithoutError) {
  const fs::path corpus = esvio::test::sourceDir() / "tests" / "fuzz" / "corpus" / "dsec_h5";
  for (const char* name : {"valid.bin", "chunked_deflate.bin"}) {
    std::ifstream in(corpus / name, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NO_THROW(esvio::fuzz::dsecH5(
        esvio::test::scratchDir(), reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()))
        << name;
  }
}

// The seeds of the event-file targets are valid files: they must reach the decoding loops. The
// inputs the fuzzers found (crash-*) are bad files and may end in an InputError.
TEST(FuzzCorpus, EventFileSeedsReadWithoutError) {
  const fs::path corpus = esvio::test::sourceDir() / "tests" / "fuzz" / "corpus";
  for (const char* target : {"prophesee_raw", "aedat4", "ros_messages"}) {
    for (const auto& e : fs::directory_iterator(corpus / target)) {
      if (e.path().filename().string().rfind("crash-", 0) == 0) continue;
      std::ifstream in(e.path(), std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), {});
      const auto* d = reinterpret_cast<const uint8_t*>(bytes.data());
      if (std::string(target) == "aedat4") {
        EXPECT_NO_THROW(esvio::fuzz::aedat4(esvio::test::scratchDir(), d, bytes.size()))
            << e.path();
      } else if (std::string(target) == "ros_messages") {
        EXPECT_NO_THROW(esvio::fuzz::rosMessages(esvio::test::scratchDir(), d, bytes.size()))
            << e.path();
      } else {
        EXPECT_NO_THROW(esvio::fuzz::propheseeRaw(esvio::test::scratchDir(), d, bytes.size()))
            << e.path();
      }
    }
  }
}
