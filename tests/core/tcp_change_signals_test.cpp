// ChangeSet, test files and stems, and the per-test change signals (own file, co-failure, names).
#include <gtest/gtest.h>

#include "core/rl/rng.h"

#include <string>
#include <vector>

#include "core/tcp/change_evidence.h"
#include "core/tcp/change_set.h"
#include "core/tcp/change_signals.h"
#include "core/tcp/name_facts.h"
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

// NameFacts hold what a name says once; the signals read with them must be the signals read without, for
// every kind of id (pytest, RSpec, JUnit classes and methods, parameterised, "./"-prefixed, camel case),
// with no file, the id's own file and another file, against changes that do and do not name them.
TEST(NameFacts, SignalsReadWithTheFactsEqualThoseWorkedOutFromTheName) {
  const std::vector<std::string> ids = {
      "tests/test_lexer.py::test_one",      "tests/test_lexer.py::TestX::test_two[a b]",
      "./tests/test_parser.py::test_one",   "spec/models/user_spec.rb",
      "spec/models/user_spec.rb#L12",       "org.apache.spark.storage.BlockManagerSuite",
      "org.apache.spark.storage.DiskStoreSuite.testRead", "FooTest.barBaz",
      "com.x.HTTPServerTest#testGet(int)",  "test_utils",
      "tests/unit/test-io.js",              "x"};
  const std::vector<std::string> files = {"", "tests/test_lexer.py", "./tests/test_parser.py", "spec/models/user_spec.rb",
                                          "src/other_test.cpp", "tests/unit/test-io.js"};
  const std::vector<std::string> pool = {"tests/test_lexer.py", "src/lexer.py",  "src/parser.py",   "app/models/user.rb",
                                         "core/BlockManager.scala",  "core/storage/DiskStore.scala", "src/Foo.java",
                                         "src/http/HttpServer.java", "lib/utils.py", "src/io.js",      "src/other.cpp",
                                         "spec/models/user_spec.rb", "./tests/test_parser.py"};
  NameFacts facts;
  for (const std::string& id : ids) facts.append(id);
  ASSERT_EQ(facts.size(), ids.size());
  rl::Rng rng(3);
  const ChangeEvidence evidence;
  for (int round = 0; round < 400; ++round) {
    std::vector<std::string> changed;
    for (std::size_t k = rng.below(5); k > 0; --k) changed.push_back(pool[rng.below(pool.size())]);
    const ChangeSet change(changed);
    std::vector<ChangeSubject> plain, with_facts;
    for (std::uint32_t i = 0; i < ids.size(); ++i) {
      const std::string& file = files[rng.below(files.size())];
      plain.push_back({ids[i], file, i});
      with_facts.push_back({ids[i], file, i, &facts});
      ASSERT_EQ(own_file_changed(ids[i], file, facts.of(i), change), own_file_changed(ids[i], file, change))
          << ids[i] << " with file '" << file << "' in round " << round;
    }
    const auto want = change_signals(change, evidence, plain);
    const auto got = change_signals(change, evidence, with_facts);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      ASSERT_EQ(got[i].own, want[i].own) << ids[i] << " round " << round;
      ASSERT_EQ(got[i].names, want[i].names) << ids[i] << " round " << round;
    }
  }
}

TEST(NameFacts, AnIdTheFactsDoNotHaveIsWorkedOutFromItsName) {
  NameFacts facts;
  facts.append("tests/test_lexer.py::test_one");
  const ChangeSet change({"tests/test_parser.py"});
  const std::vector<ChangeSubject> subjects = {{"tests/test_parser.py::test_x", "", 5, &facts},
                                               {"tests/test_parser.py::test_y", "", 0xffffffffu, &facts}};
  const auto s = change_signals(change, ChangeEvidence{}, subjects);
  EXPECT_TRUE(s[0].own);
  EXPECT_TRUE(s[1].own);
}

}  // namespace
}  // namespace qprio::tcp
