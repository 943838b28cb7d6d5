// The sanitizer pass of tools/run_tests.sh skips a few long tests by name (ctest -E, a regex
// search). Each entry must skip exactly the test it names: an unanchored entry also skipped every
// test it is a prefix of, among them the garbage-input test the sanitizers are most needed for.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace {

// The lines of run_tests.sh that define the skip list, evaluated by bash: the whole -E regex,
// then one regex per entry.
std::vector<std::string> skipDefinition(const fs::path& dir) {
  std::ifstream in(esvio::test::sourceDir() / "tools" / "run_tests.sh");
  std::string line, defs;
  while (std::getline(in, line))
    if (line.rfind("asan_skip", 0) == 0) defs += line + "\n";
  defs += "printf '%s\\n' \"$asan_skip\"\n";
  defs +=
      "for t in \"${asan_skip_tests[@]}\"; do printf '%s\\n' \"$(asan_skip_regex \"$t\")\"; done\n";
  const fs::path file = dir / "skip.sh";
  std::ofstream(file) << defs;
  std::string out;
  if (FILE* p = popen(("bash '" + file.string() + "' 2>&1").c_str(), "r")) {
    char buf[4096];
    for (std::size_t n; (n = fread(buf, 1, sizeof(buf), p)) > 0;) out.append(buf, n);
    pclose(p);
  }
  std::vector<std::string> lines;
  std::stringstream ss(out);
  while (std::getline(ss, line)) lines.push_back(line);
  return lines;
}

// The ctest names of every test in the sources -> its "Suite.Test": TEST / TEST_F as
// "Suite.Test", TEST_P as "Prefix/Suite.Test/0" for each INSTANTIATE_TEST_SUITE_P in its file.
std::map<std::string, std::string> testNames() {
  std::map<std::string, std::string> names;
  const std::regex test(R"(\bTEST(_F|_P)?\(\s*(\w+)\s*,\s*(\w+)\s*\))");
  const std::regex inst(R"(\bINSTANTIATE_TEST_SUITE_P\(\s*(\w+)\s*,\s*(\w+)\s*,)");
  for (const auto& e : fs::recursive_directory_iterator(esvio::test::sourceDir() / "tests")) {
    if (e.path().extension() != ".cpp") continue;
    std::ifstream in(e.path());
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    std::multimap<std::string, std::string> prefixes;  // suite -> instantiation prefix
    for (std::sregex_iterator it(text.begin(), text.end(), inst), end; it != end; ++it)
      prefixes.emplace((*it)[2].str(), (*it)[1].str());
    for (std::sregex_iterator it(text.begin(), text.end(), test), end; it != end; ++it) {
      const std::string base = (*it)[2].str() + "." + (*it)[3].str();
      if ((*it)[1].str() != "_P") {
        names[base] = base;
        continue;
      }
      const auto [b, e2] = prefixes.equal_range((*it)[2].str());
      for (auto p = b; p != e2; ++p) names[p->second + "/" + base + "/0"] = base;
    }
  }
  return names;
}

}  // namespace

TEST(CiSkipList, SanitizerSkipsExactlyTheNamedTests) {
  const std::vector<std::string> def = skipDefinition(esvio::test::scratchDir());
  ASSERT_GE(def.size(), 1u);
  const std::regex skip(def[0], std::regex::extended);  // CMake's regexes are POSIX-like
  const std::map<std::string, std::string> names = testNames();
  ASSERT_GT(names.size(), 100u);
  const std::string garbage = "DynamicInit.RejectsNoMotionTooFewFeaturesAndGarbage";
  ASSERT_EQ(names.count(garbage), 1u);
  EXPECT_FALSE(std::regex_search(garbage, skip)) << def[0];

  // Each entry names one existing test (all its parameters), and the whole pattern skips
  // exactly the union of the entries: nothing by prefix.
  std::set<std::string> by_entries;
  for (std::size_t i = 1; i < def.size(); ++i) {
    const std::regex entry("^(" + def[i] + ")$", std::regex::extended);
    std::set<std::string> tests;
    for (const auto& [name, base] : names)
      if (std::regex_search(name, entry)) {
        tests.insert(base);
        by_entries.insert(name);
      }
    EXPECT_EQ(tests.size(), 1u) << def[i];
  }
  std::set<std::string> by_pattern;
  for (const auto& [name, base] : names)
    if (std::regex_search(name, skip)) by_pattern.insert(name);
  EXPECT_EQ(by_pattern, by_entries);
  EXPECT_EQ(def.size() - 1, 17u);
  EXPECT_EQ(by_pattern.size(), 17u);  // (ctest has 21: two of them run over 3 scenes each)
}
