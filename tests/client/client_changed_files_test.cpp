// The change list of `--changed-files` (one path per line) and its fit to qpriod's bounds, and how a
// runner's reported test file becomes a repository-relative path. No processes, no network.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "client/changed_files.h"
#include "client/source_file.h"

namespace qprio::client {
namespace {

using Files = std::vector<std::string>;

// "f" + "3" (built by appending: GCC 12 warns falsely about operator+ on a temporary here).
std::string numbered(std::size_t n) {
  std::string name("f");
  name.append(std::to_string(n));
  return name;
}

Files read(const std::string& text) {
  std::istringstream in(text);
  return read_changed_files(in);
}

TEST(ChangedFilesReader, OnePathPerLineWithBlankLinesIgnored) {
  EXPECT_EQ(read("src/a.cc\n\nsrc/b.h\n   \n\t\ndocs/x y.md\n"), (Files{"src/a.cc", "src/b.h", "docs/x y.md"}));
}

TEST(ChangedFilesReader, ToleratesCrlfAndAMissingLastNewline) {
  EXPECT_EQ(read("src/a.cc\r\n\r\nsrc/b.h"), (Files{"src/a.cc", "src/b.h"}));
}

TEST(ChangedFilesReader, KeepsBlanksThatArePartOfAPath) {
  // A path may begin or end with a blank; only a whole blank line is nothing.
  EXPECT_EQ(read(" lead.txt\ntrail.txt \n"), (Files{" lead.txt", "trail.txt "}));
}

TEST(ChangedFilesReader, EmptyInputIsAnEmptyList) { EXPECT_TRUE(read("").empty()); }

TEST(ChangedFilesFit, MergesRepeatsKeepingTheFirstPlace) {
  Files files = {"b", "a", "b", "c", "a"};
  EXPECT_EQ(fit_changed_files(files), "");
  EXPECT_EQ(files, (Files{"b", "a", "c"}));
}

TEST(ChangedFilesFit, DropsPathsLongerThanQpriodTakesAndSaysSo) {
  Files files = {"a", std::string(kMaxChangedFileBytes, 'x'), std::string(kMaxChangedFileBytes + 1, 'y')};
  const std::string why = fit_changed_files(files);
  EXPECT_NE(why.find("1 changed paths longer than 4096 bytes"), std::string::npos) << why;
  EXPECT_EQ(files, (Files{"a", std::string(kMaxChangedFileBytes, 'x')}));
}

TEST(ChangedFilesFit, AListOverTheLimitIsDroppedEntirelyRatherThanTruncated) {
  Files files;
  for (std::size_t i = 0; i <= kMaxChangedFiles; ++i) files.push_back(numbered(i));
  const std::string why = fit_changed_files(files);
  EXPECT_TRUE(files.empty());
  EXPECT_NE(why.find("100001 changed files"), std::string::npos) << why;
  Files at_limit;
  for (std::size_t i = 0; i < kMaxChangedFiles; ++i) at_limit.push_back(numbered(i));
  EXPECT_EQ(fit_changed_files(at_limit), "");
  EXPECT_EQ(at_limit.size(), kMaxChangedFiles);
}

TEST(ChangedFilesFit, DropsPathsThatAreNotUtf8WhichQpriodWouldRefuse) {
  Files files = {"caf\xc3\xa9.txt", "latin1-caf\xe9.txt", "\xed\xa0\x80surrogate", "\xc0\xafoverlong", "ok"};
  const std::string why = fit_changed_files(files);
  EXPECT_EQ(files, (Files{"caf\xc3\xa9.txt", "ok"}));
  EXPECT_NE(why.find("3 changed paths that are not valid UTF-8"), std::string::npos) << why;
  EXPECT_TRUE(is_valid_utf8("\xf0\x9f\x98\x80 emoji"));
  EXPECT_FALSE(is_valid_utf8("\xf4\x90\x80\x80"));  // past U+10FFFF
  EXPECT_FALSE(is_valid_utf8("cut \xe2\x82"));
}

TEST(RepositoryPaths, AbsolutePathsBelowTheTopLevelBecomeRelative) {
  const RepositoryPaths paths(std::filesystem::path("/builds/shop/"), "/builds/shop/build");
  EXPECT_EQ(paths.relative("/builds/shop/tests/cart_test.cc"), "tests/cart_test.cc");
  EXPECT_EQ(paths.relative("/builds/shop/build/../src/x.test.js"), "src/x.test.js");
  EXPECT_EQ(paths.relative("/usr/include/gtest/gtest.h"), "");  // outside the checkout: not sent
  EXPECT_EQ(paths.relative("/builds/shop"), "");
  EXPECT_EQ(paths.relative("/builds/shopping/a.cc"), "");  // a sibling with a common prefix is outside
}

TEST(RepositoryPaths, WithoutACheckoutAbsolutePathsAreRelativeToTheWorkingDirectory) {
  const RepositoryPaths paths(std::nullopt, "/work/app");
  EXPECT_EQ(paths.relative("/work/app/__tests__/a.test.js"), "__tests__/a.test.js");
  EXPECT_EQ(paths.relative("/elsewhere/a.test.js"), "");
}

TEST(RepositoryPaths, RelativePathsAreKeptNormalisedUnlessTheyLeaveTheirBase) {
  const RepositoryPaths paths(std::filesystem::path("/repo"), "/repo");
  EXPECT_EQ(paths.relative("tests/unit/test_parser.py"), "tests/unit/test_parser.py");  // pytest: rootdir-relative
  EXPECT_EQ(paths.relative("./tests/./a/../test_b.py"), "tests/test_b.py");
  EXPECT_EQ(paths.relative("../src/widget_test.cc"), "");  // GoogleTest compiled from a build directory
  EXPECT_EQ(paths.relative(""), "");
  EXPECT_EQ(paths.relative(std::string(kMaxChangedFileBytes + 1, 'p')), "");
}

}  // namespace
}  // namespace qprio::client
