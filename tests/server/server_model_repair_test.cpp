// repair_project_model: a project whose model, history or change-evidence blob is corrupt on disk is
// rebuilt from the raw results the store still holds, oldest first, and then ranks as a fresh replay of
// those results does; the rebuilt model is written back as the next version and loads again; a test whose
// own history is unreadable is replayed without the file only that history knew; under retention only the
// retained cycles are replayed, and the log line says how many were not; an unknown project is null, and a
// project with no results left is answered by an untrained model instead of failing forever.
// A real SQLite file in a temporary directory, damaged with SQL as a bad disk would leave it.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "core/tcp/byte_codec.h"
#include "core/tcp/change_set.h"
#include "core/tcp/prioritizer.h"
#include "server/service/model_mapping.h"
#include "server/service/model_repair.h"
#include "server/store/sqlite/sqlite_store.h"
#include "tests/support/captured_log.h"
#include "tests/support/learned_project.h"
#include "tests/support/sqlite_file.h"
#include "tests/support/temp_dir.h"

namespace qprio::server {
namespace {

using qprio::testing::LearnedProject;
using qprio::testing::merged;
using qprio::testing::run_sql;
using tcp::Verdict;

// Posted in an order that is not the name order (the store keeps and replays results by name), each
// with a file of its own that only its history keeps (stored results have none).
const std::vector<std::string> kTests = {"zeta", "alpha", "mu", "beta", "omega", "kappa"};
std::string file_of(const std::string& test) { return "tests/" + test + "_test.py"; }

struct PostedCycle {
  std::vector<tcp::MergedResult> results;
  std::vector<std::string> changed_files;
};

// Cycle k: one test fails in turn (another one too every third cycle), with that test's source changed.
PostedCycle posted_cycle(std::size_t k) {
  PostedCycle c;
  for (std::size_t i = 0; i < kTests.size(); ++i) {
    const bool fails = i == k % kTests.size() || (k % 3 == 0 && i == (k + 2) % kTests.size());
    c.results.push_back(merged(kTests[i], fails ? Verdict::failed : Verdict::passed,
                               0.5 + 0.25 * static_cast<double>((i + k) % 4), file_of(kTests[i])));
  }
  c.results[(k + 1) % kTests.size()].flaky = k % 4 == 1;
  c.changed_files = {"src/" + kTests[k % kTests.size()] + ".py"};
  return c;
}

constexpr std::size_t kCycles = 8;

// A fresh prioritizer that learned cycles [first, kCycles) as the store holds them: each cycle's results
// by name, without the files of `without_file`.
tcp::Prioritizer fresh_replay(std::size_t first, const std::set<std::string>& without_file = {}) {
  tcp::Prioritizer replay;
  for (std::size_t k = first; k < kCycles; ++k) {
    PostedCycle c = posted_cycle(k);
    std::sort(c.results.begin(), c.results.end(), [](const auto& a, const auto& b) { return a.test < b.test; });
    for (auto& m : c.results)
      if (without_file.contains(m.test)) m.file.clear();
    replay.learn(c.results, tcp::ChangeSet(c.changed_files));
  }
  return replay;
}

void expect_ranks_as(const tcp::Prioritizer& repaired, const tcp::Prioritizer& replay) {
  EXPECT_TRUE(repaired.model() == replay.model());
  EXPECT_EQ(repaired.cycles_seen(), replay.cycles_seen());
  EXPECT_TRUE(repaired.change_evidence() == replay.change_evidence());
  for (const auto& test : kTests) {
    EXPECT_EQ(repaired.id_of(test), replay.id_of(test)) << test;
    ASSERT_NE(repaired.history(test), nullptr) << test;
    EXPECT_TRUE(*repaired.history(test) == *replay.history(test)) << test;
  }
  EXPECT_EQ(repaired.rank(kTests), replay.rank(kTests));
  for (std::size_t k = 0; k < kTests.size(); ++k) {
    const tcp::ChangeSet changes(posted_cycle(k).changed_files);
    EXPECT_EQ(repaired.rank(kTests, repaired.histories_of(kTests), changes),
              replay.rank(kTests, replay.histories_of(kTests), changes))
        << "with the change of cycle " << k;
  }
}

class ModelRepair : public ::testing::Test {
 protected:
  ModelRepair() : store(dir.file("qprio.db"), options()) {}

  static store::StoreOptions options() {
    store::StoreOptions o;
    o.synchronous = store::Synchronous::off;  // durability is the store tests' business
    return o;
  }

  // Commits every posted cycle as the daemon does (an evidence checkpoint with each cycle, so there is
  // a stored evidence blob to damage).
  void commit_all() {
    LearnedProject project(store, "p", 1);
    for (std::size_t k = 0; k < kCycles; ++k) project.commit(posted_cycle(k).results, posted_cycle(k).changed_files);
  }

  // The project as the store now holds it decodes, at `version`, and ranks as `replay` does.
  void expect_written_back(std::uint64_t version, const tcp::Prioritizer& replay) {
    auto state = store.load_project_state("p");
    ASSERT_TRUE(state && state->model);
    EXPECT_EQ(state->model->version, version);
    ProjectModel loaded;
    ASSERT_NO_THROW(loaded = project_model_from(std::move(*state)));
    EXPECT_EQ(loaded.version, version);
    expect_ranks_as(loaded.prioritizer, replay);
  }

  qprio::testing::TempDir dir;
  store::SqliteStore store;
};

TEST_F(ModelRepair, RepairRebuildsAModelWhoseBlobIsCorrupt) {
  commit_all();
  run_sql(dir.file("qprio.db"), "UPDATE model_checkpoints SET model_blob = x'00112233445566778899'");
  ASSERT_THROW(project_model_from(*store.load_project_state("p")), tcp::DecodeError);

  qprio::testing::CapturedLog log;
  const ProjectModelPtr repaired = repair_project_model(store, "p", "model blob: bad magic");
  ASSERT_NE(repaired, nullptr);
  EXPECT_EQ(repaired->version, kCycles + 1);  // the next version, not the damaged one again
  EXPECT_EQ(repaired->evidence_pending, 0u);
  expect_ranks_as(repaired->prioritizer, fresh_replay(0));
  expect_written_back(kCycles + 1, fresh_replay(0));
  // The files came from the stored histories, which still decode.
  for (const auto& test : kTests) EXPECT_EQ(repaired->prioritizer.history(test)->file, file_of(test)) << test;
  const std::string line = log.line_with("project model rebuilt from stored results");
  EXPECT_NE(line.find("model blob: bad magic"), std::string::npos) << line;
  EXPECT_NE(line.find("cycles_replayed=8"), std::string::npos) << line;
}

TEST_F(ModelRepair, RepairRebuildsAProjectWhoseHistoryBlobIsCorruptAndReplaysThatTestWithoutItsFile) {
  commit_all();
  run_sql(dir.file("qprio.db"),
          "UPDATE test_histories SET history = x'ffff' WHERE test_id = (SELECT id FROM tests WHERE name = 'mu')");
  ASSERT_THROW(project_model_from(*store.load_project_state("p")), tcp::DecodeError);

  const ProjectModelPtr repaired = repair_project_model(store, "p", "history of mu");
  ASSERT_NE(repaired, nullptr);
  const tcp::Prioritizer replay = fresh_replay(0, {"mu"});
  expect_ranks_as(repaired->prioritizer, replay);
  expect_written_back(kCycles + 1, replay);
  EXPECT_EQ(repaired->prioritizer.history("mu")->file, "");  // only its unreadable history knew it
  EXPECT_EQ(repaired->prioritizer.history("alpha")->file, file_of("alpha"));
}

TEST_F(ModelRepair, RepairRebuildsTheChangeEvidenceWhenItsBlobIsCorrupt) {
  commit_all();
  run_sql(dir.file("qprio.db"), "UPDATE change_evidence SET evidence = x'51505249'");
  ASSERT_THROW(project_model_from(*store.load_project_state("p")), tcp::DecodeError);

  const ProjectModelPtr repaired = repair_project_model(store, "p", "change evidence");
  ASSERT_NE(repaired, nullptr);
  EXPECT_FALSE(repaired->prioritizer.change_evidence().empty());
  expect_ranks_as(repaired->prioritizer, fresh_replay(0));
  expect_written_back(kCycles + 1, fresh_replay(0));
}

TEST_F(ModelRepair, UnderRetentionOnlyTheRetainedCyclesAreReplayedOldestFirst) {
  commit_all();
  const store::PruneStep pruned = store.prune_results("p", 3, 0, 1'000'000, 1'000);
  ASSERT_EQ(pruned.cycles, kCycles - 3);
  run_sql(dir.file("qprio.db"), "UPDATE model_checkpoints SET model_blob = x'00'");

  qprio::testing::CapturedLog log;
  const ProjectModelPtr repaired = repair_project_model(store, "p", "model blob");
  ASSERT_NE(repaired, nullptr);
  EXPECT_EQ(repaired->prioritizer.cycles_seen(), 3u);
  expect_ranks_as(repaired->prioritizer, fresh_replay(kCycles - 3));
  // Replayed newest first, the same cycles would have taught another history.
  tcp::Prioritizer newest_first;
  for (std::size_t k = kCycles; k-- > kCycles - 3;) {
    PostedCycle c = posted_cycle(k);
    std::sort(c.results.begin(), c.results.end(), [](const auto& a, const auto& b) { return a.test < b.test; });
    newest_first.learn(c.results, tcp::ChangeSet(c.changed_files));
  }
  // alpha failed in the newest cycle only: oldest first, its last run is that failure.
  EXPECT_TRUE(repaired->prioritizer.history("alpha")->last_failed());
  EXPECT_FALSE(newest_first.history("alpha")->last_failed());
  const std::string line = log.line_with("project model rebuilt from stored results");
  EXPECT_NE(line.find("cycles_replayed=3"), std::string::npos) << line;
  EXPECT_NE(line.find("cycles_without_results=5"), std::string::npos) << line;
}

TEST_F(ModelRepair, RepairOfAnUnknownProjectIsNullAndCreatesNothing) {
  commit_all();
  EXPECT_EQ(repair_project_model(store, "nobody", "no such project"), nullptr);
  EXPECT_FALSE(store.project_exists("nobody"));
  EXPECT_EQ(store.model_version("p"), kCycles);  // and another project is left as it was
}

TEST_F(ModelRepair, WithNoResultsLeftTheProjectIsAnsweredByAnUntrainedModel) {
  commit_all();
  // Nothing to replay: every raw result is gone, and the model cannot be read.
  run_sql(dir.file("qprio.db"), "DELETE FROM results; UPDATE model_checkpoints SET model_blob = x'00'");

  const ProjectModelPtr repaired = repair_project_model(store, "p", "model blob");
  ASSERT_NE(repaired, nullptr);
  EXPECT_EQ(repaired->version, kCycles + 1);
  EXPECT_EQ(repaired->prioritizer.cycles_seen(), 0u);
  EXPECT_EQ(repaired->prioritizer.histories(), 0u);
  // Written back: the project loads again, untrained, and ranks every test cold.
  auto state = store.load_project_state("p");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, kCycles + 1);
  EXPECT_TRUE(state->histories.empty());
  ProjectModel loaded;
  ASSERT_NO_THROW(loaded = project_model_from(std::move(*state)));
  EXPECT_EQ(loaded.prioritizer.rank(kTests), tcp::Prioritizer{}.rank(kTests));
}

}  // namespace
}  // namespace qprio::server
