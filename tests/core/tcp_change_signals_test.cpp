// ChangeSet, test files and stems, and the per-test change signals (own file, co-failure, names).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/tcp/change_evidence.h"
#include "core/tcp/change_set.h"
#include "core/tcp/change_signals.h"
#include "core/tcp/test_file.h"

namespace qprio::tcp {
namespace {

TEST(ChangeSet, MergesDuplicatesAndLeadingDotSlash) {
  const ChangeSet c({"b/x.c", "./b/x.c", "a.c", "a.c"});
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.files()[0], "a.c");
  EXPECT_TRUE(c.contains("b/x.c"));
  EXPECT_TRUE(c.contains("./b/x.c"));
  EXPECT_FALSE(c.contains("b/y.c"));
}

TEST(ChangeSet, KeysAreFilesAndEveryDirectory) {
  const ChangeSet c({"core/src/a/B.scala", "core/x.py"});
  const std::vector<std::string> keys(c.keys().begin(), c.keys().end());
  EXPECT_EQ(keys, (std::vector<std::string>{"core/", "core/src/", "core/src/a/", "core/src/a/B.scala", "core/x.py"}));
}

TEST(ChangeSet, AChangeOfTooManyFilesTeachesNoKeysButStillMatchesOwnFiles) {
  std::vector<std::string> files;
  for (std::size_t i = 0; i <= ChangeSet::kMaxEvidenceFiles; ++i) files.push_back("d/f" + std::to_string(i) + ".c");
  const ChangeSet c(files);
  EXPECT_TRUE(c.keys().empty());
  EXPECT_FALSE(c.has_tokens());
  EXPECT_TRUE(own_file_changed("d/f7.c", "", c));
  EXPECT_LT(c.evidence_weight(), 0.01);
}

TEST(ChangeSet, EvidenceWeightFallsBeyondATypicalChange) {
  EXPECT_EQ(ChangeSet({"a", "b"}).evidence_weight(), 1.0);
  std::vector<std::string> files;
  for (int i = 0; i < 16; ++i) files.push_back(std::string("f") += std::to_string(i));
  EXPECT_DOUBLE_EQ(ChangeSet(files).evidence_weight(), 0.5);
}

TEST(TestFile, StemsDropTestAffixesCaseAndSeparators) {
  EXPECT_EQ(id_stem("org.apache.spark.ml.tuning.CrossValidatorSuite"), "crossvalidator");
  EXPECT_EQ(file_stem("mllib/src/main/scala/org/apache/spark/ml/tuning/CrossValidator.scala"), "crossvalidator");
  EXPECT_EQ(id_stem("pyspark.ml.tests.test_algorithms"), "algorithms");
  EXPECT_EQ(file_stem("python/pyspark/ml/tests/test_algorithms.py"), "algorithms");
  EXPECT_EQ(file_stem("spec/foo_bar_spec.rb"), "foobar");
  EXPECT_EQ(file_stem("lib/foo_bar.rb"), "foobar");
  EXPECT_EQ(file_stem("src/widget.test.js"), "widget");
  EXPECT_EQ(id_stem("com.acme.FooTest.testBar"), "foo");
  EXPECT_EQ(id_stem("TestParser"), "parser");
  EXPECT_EQ(id_stem("Testament"), "testament");
}

TEST(TestFile, PathLikeIdsNameTheirFile) {
  EXPECT_EQ(file_of_id("tests/test_x.py::test_y"), "tests/test_x.py");
  EXPECT_EQ(file_of_id("test_x.py::TestA::test_y"), "test_x.py");
  EXPECT_EQ(file_of_id("spec/foo_spec.rb"), "spec/foo_spec.rb");
  EXPECT_EQ(file_of_id("org.x.FooSuite"), "");
}

TEST(TestFile, OwnFileChangedByFileIdOrStem) {
  const ChangeSet c({"src/parser.py", "tests/test_lexer.py", "core/BlockManager.scala"});
  EXPECT_TRUE(own_file_changed("anything", "tests/test_lexer.py", c));         // its file
  EXPECT_TRUE(own_file_changed("tests/test_lexer.py::test_one", "", c));       // the id's file
  EXPECT_TRUE(own_file_changed("tests/test_parser.py::test_one", "", c));      // stem of a changed source
  EXPECT_TRUE(own_file_changed("org.apache.spark.storage.BlockManagerSuite", "", c));
  EXPECT_FALSE(own_file_changed("org.apache.spark.storage.DiskStoreSuite", "", c));
  EXPECT_FALSE(own_file_changed("tests/test_lexer.py::x", "", ChangeSet{}));
}

TEST(TestFile, TokensSplitCamelCaseAcronymsAndSeparators) {
  EXPECT_EQ(name_tokens("org.apache.HTTPServerSuite"), (std::vector<std::string>{"org", "apache", "http", "server", "suite"}));
  // One-letter words are dropped; digits stay inside a word.
  EXPECT_EQ(name_tokens("a/b_c-dd/x2y.py"), (std::vector<std::string>{"dd", "x2y", "py"}));
}

TEST(ChangeSignals, EmptyChangeSaysNothing) {
  const ChangeEvidence e;
  const std::vector<ChangeSubject> subjects = {{"a", "", 0}, {"b", "", 1}};
  for (const ChangeSignal& s : change_signals(ChangeSet{}, e, subjects)) {
    EXPECT_FALSE(s.own);
    EXPECT_EQ(s.co_failure, 0.0);
    EXPECT_EQ(s.names, 0.0);
    EXPECT_EQ(change_level(s), 0);
  }
}

TEST(ChangeSignals, CoFailureComesFromTheStrongestKeyAndADirectoryLendsItsEvidence) {
  ChangeEvidence e;
  // Test 1 failed each of the three times storage/ changed; test 0 never did.
  for (const char* file : {"core/storage/Disk0.scala", "core/storage/Disk1.scala", "core/storage/Disk2.scala"})
    e.learn(ChangeSet({file}), std::vector<std::uint32_t>{1});
  const std::vector<ChangeSubject> subjects = {{"x.ASuite", "", 0}, {"x.BSuite", "", 1}, {"x.New", "", 0xffffffffu}};
  // A file never changed before: its directory's rate carries over.
  const ChangeSet change({"core/storage/Never.scala"});  // co_key views into it
  const auto s = change_signals(change, e, subjects);
  EXPECT_EQ(s[0].co_failure, 0.0);
  EXPECT_GT(s[1].co_failure, 0.5);
  EXPECT_EQ(s[1].co_key, "core/");  // the directories tie; the first key with the best rate is kept
  EXPECT_EQ(s[1].co_rate.failures, 3u);
  EXPECT_EQ(s[1].co_rate.changes, 3u);
  EXPECT_EQ(s[2].co_failure, 0.0);
  EXPECT_GT(change_level(s[1]), change_level(s[0]));
}

TEST(ChangeSignals, NamesWeighRareSharedTokens) {
  const ChangeEvidence e;
  const std::vector<ChangeSubject> subjects = {{"org.spark.storage.BlockManagerSuite", "", 0},
                                               {"org.spark.sql.JoinSuite", "", 1},
                                               {"org.spark.ml.TreeSuite", "", 2}};
  const ChangeSet change({"core/src/main/scala/org/spark/storage/BlockManager.scala"});
  const auto s = change_signals(change, e, subjects);
  EXPECT_GT(s[0].names, 0.5);  // storage, block, manager: rare and mentioned
  EXPECT_EQ(s[1].names, 0.0);  // org, spark, suite are everyone's: they weigh nothing
  EXPECT_EQ(s[2].names, 0.0);
}

}  // namespace
}  // namespace qprio::tcp
