// lastDataLine: where a text stream ends, read from the end of the file.
#include <gtest/gtest.h>

#include <string>

#include "estimator/io/text_parse.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

TEST(LastDataLine, SkipsBlanksAndCommentsAndReadsLargeFilesFromTheEnd) {
  const auto dir = test::scratchDir();
  EXPECT_EQ(lastDataLine(test::writeFile(dir, "a.csv", "t,x\n1,2\n3,4\r\n\n# end\n  \n")), "3,4");
  EXPECT_EQ(lastDataLine(test::writeFile(dir, "b.csv", "t,x\n1,2\n5,6")), "5,6");
  EXPECT_EQ(lastDataLine(test::writeFile(dir, "c.csv", "only")), "only");
  EXPECT_EQ(lastDataLine(test::writeFile(dir, "d.csv", "# c\n\n")), "");
  EXPECT_EQ(lastDataLine((dir / "missing.csv").string()), "");
  // 200 KB: only the tail is read, and a line cut by the 64 KiB window is never returned.
  std::string big = "t,x\n";
  for (int i = 0; i < 20000; ++i) big += std::to_string(i) + ",123456\n";
  EXPECT_EQ(lastDataLine(test::writeFile(dir, "e.csv", big)), "19999,123456");
  EXPECT_EQ(lastDataLine(test::writeFile(dir, "f.csv", "1,2\n" + std::string(70000, 'x'))), "");
  EXPECT_EQ(
      lastDataLine(test::writeFile(dir, "g.csv", "1,2\n" + std::string(70000, 'x') + "\n3,4")),
      "3,4");
}

}  // namespace
}  // namespace esvio::io
