// `qpriod backup` against a real daemon's real database file: backups taken while writers post are
// consistent (integrity_check ok, every cycle acknowledged before the backup began is in it, whole),
// a daemon started on a backup serves them, and the restore check refuses damaged, foreign and
// too-new files with a message saying why.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/store/sqlite/connection.h"
#include "tests/support/daemon.h"
#include "tests/support/temp_dir.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;
using qprio::testing::ProcessResult;
using qprio::testing::run_qpriod;
using qprio::testing::TempDir;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string numbered(const char* prefix, int i) { return std::string(prefix).append(std::to_string(i)); }

json cycle_body(const std::string& id, int c, int n) {
  json results = json::array();
  for (int k = 0; k < n; ++k) {
    const bool failed = (k * 7 + c) % 11 == 0;
    results.push_back({{"test", numbered("t", k)}, {"verdict", failed ? "failed" : "passed"}, {"duration", 0.5 + k % 5}});
  }
  return {{"cycle", id}, {"results", std::move(results)}};
}

std::string text_of(const ProcessResult& r) { return "exit " + std::to_string(r.exit_code) + ": " + r.output; }

std::int64_t scalar(const fs::path& db, const std::string& sql) {
  qprio::store::ConnectionOptions options;
  options.read_only = true;
  qprio::store::Connection c(db, options);
  auto s = c.prepare(sql);
  EXPECT_TRUE(s.step()) << sql;
  return s.column_int(0);
}

struct Acknowledged {
  std::string project;
  std::string cycle;
  int tests = 0;
};

TEST(DaemonBackup, BackupsTakenWhileWritersPostHoldEveryAcknowledgedCycle) {
  Daemon daemon;
  TempDir backups;
  constexpr int kWriters = 3;
  constexpr int kTests = 120;
  std::mutex mutex;
  std::vector<Acknowledged> acknowledged;
  std::atomic<bool> stop{false};
  std::atomic<int> failures{0};
  std::vector<std::thread> writers;
  for (int w = 0; w < kWriters; ++w) {
    writers.emplace_back([&, w] {
      auto cli = daemon.client();
      const std::string project = numbered("proj", w);
      for (int c = 0; !stop && c < 100000; ++c) {
        const std::string id = numbered("c", c);
        auto res = cli.Post("/api/v1/projects/" + project + "/cycles", cycle_body(id, c, kTests).dump(),
                            "application/json");
        if (!res || res->status != 201) {
          ++failures;
          continue;
        }
        std::lock_guard lock(mutex);
        acknowledged.push_back({project, id, kTests});
      }
    });
  }
  // Let the writers get going, then take three backups while they keep posting.
  while (true) {
    std::this_thread::sleep_for(50ms);
    std::lock_guard lock(mutex);
    if (acknowledged.size() >= 6) break;
  }
  std::vector<std::pair<fs::path, std::vector<Acknowledged>>> taken;
  for (int b = 0; b < 3; ++b) {
    std::vector<Acknowledged> before;
    {
      std::lock_guard lock(mutex);
      before = acknowledged;
    }
    const fs::path file = backups.path() / numbered("backup", b).append(".db");
    const ProcessResult r = run_qpriod({"backup", "--db", daemon.db_path().string(), "--to", file.string()});
    ASSERT_EQ(r.exit_code, 0) << text_of(r);
    EXPECT_NE(r.output.find("integrity ok"), std::string::npos) << r.output;
    taken.emplace_back(file, std::move(before));
    std::this_thread::sleep_for(100ms);
  }
  std::size_t after_backups = 0;
  {
    std::lock_guard lock(mutex);
    after_backups = acknowledged.size();
  }
  stop = true;
  for (auto& t : writers) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GT(after_backups, taken.front().second.size()) << "the writers did not post during the backups";

  for (const auto& [file, before] : taken) {
    // The restore check, as an operator runs it before restoring.
    const ProcessResult check = run_qpriod({"backup", "--check", file.string()});
    ASSERT_EQ(check.exit_code, 0) << text_of(check);
    EXPECT_NE(check.output.find("integrity ok"), std::string::npos) << check.output;
    // Whole cycles only: every cycle in the backup has all its results.
    EXPECT_EQ(scalar(file, "SELECT count(*) FROM cycles c WHERE c.tests <> (SELECT count(*) FROM results r"
                           " WHERE r.cycle_id = c.id)"),
              0);
    EXPECT_GE(scalar(file, "SELECT count(*) FROM cycles"), static_cast<std::int64_t>(before.size()));
  }

  // Restore the last backup into a fresh directory and serve it: every cycle acknowledged before that
  // backup started is there, with all its results.
  TempDir restored_dir;
  fs::copy_file(taken.back().first, restored_dir.path() / "qprio.db");
  DaemonOptions options;
  options.dir = restored_dir.path();
  Daemon restored(options);
  auto cli = restored.client();
  for (const Acknowledged& a : taken.back().second) {
    auto res = cli.Get("/api/v1/projects/" + a.project + "/cycles/" + a.cycle);
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << a.project << "/" << a.cycle << " " << res->body;
    EXPECT_EQ(json::parse(res->body)["results"].size(), static_cast<std::size_t>(a.tests));
  }
  // The restored database takes new cycles (it was migrated and switched to WAL on open).
  auto res = cli.Post("/api/v1/projects/proj0/cycles", cycle_body("after-restore", 1, 5).dump(), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 201) << res->body;
  EXPECT_EQ(restored.stop(), 0);
  EXPECT_EQ(daemon.stop(), 0);
  const ProcessResult source_check = run_qpriod({"backup", "--check", daemon.db_path().string()});
  EXPECT_EQ(source_check.exit_code, 0) << text_of(source_check);
}

TEST(DaemonBackup, BackupOfAStoppedDaemonsDatabaseReplacesAnOlderBackup) {
  Daemon daemon;
  {
    auto cli = daemon.client();
    cli.Post("/api/v1/projects/p/cycles", cycle_body("c1", 1, 10).dump(), "application/json");
  }
  TempDir backups;
  const fs::path file = backups.file("qprio-backup.db");
  ASSERT_EQ(run_qpriod({"backup", "--db", daemon.db_path().string(), "--to", file.string()}).exit_code, 0);
  EXPECT_EQ(scalar(file, "SELECT count(*) FROM cycles"), 1);
  {
    auto cli = daemon.client();
    cli.Post("/api/v1/projects/p/cycles", cycle_body("c2", 2, 10).dump(), "application/json");
  }
  ASSERT_EQ(daemon.stop(), 0);
  const ProcessResult r = run_qpriod({"backup", "--db", daemon.db_path().string(), "--to", file.string()});
  ASSERT_EQ(r.exit_code, 0) << text_of(r);
  EXPECT_EQ(scalar(file, "SELECT count(*) FROM cycles"), 2);
  EXPECT_FALSE(fs::exists(fs::path(file.string() + "-wal")));  // one self-contained file
  for (const auto& entry : fs::directory_iterator(backups.path())) {
    EXPECT_EQ(entry.path(), file) << "left behind: " << entry.path();
  }
}

TEST(DaemonBackup, CheckRefusesACorruptBackup) {
  Daemon daemon;
  {
    auto cli = daemon.client();
    for (int c = 0; c < 20; ++c) cli.Post("/api/v1/projects/p/cycles", cycle_body(numbered("c", c), c, 200).dump(), "application/json");
  }
  TempDir backups;
  const fs::path file = backups.file("b.db");
  ASSERT_EQ(run_qpriod({"backup", "--db", daemon.db_path().string(), "--to", file.string()}).exit_code, 0);
  const auto size = fs::file_size(file);
  ASSERT_GT(size, 8u * 4096u);
  {
    // Scribble over a b-tree page in the middle of the file.
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>((size / 4096 / 2) * 4096));
    const std::string junk(4096, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  const ProcessResult r = run_qpriod({"backup", "--check", file.string()});
  EXPECT_EQ(r.exit_code, 1) << text_of(r);
  EXPECT_NE(r.output.find("check failed"), std::string::npos) << r.output;
}

TEST(DaemonBackup, CheckRefusesForeignAndTooNewFiles) {
  TempDir dir;
  const fs::path foreign = dir.file("foreign.db");
  {
    qprio::store::Connection c(foreign, qprio::store::ConnectionOptions{});
    c.exec("CREATE TABLE t (x INTEGER)");
  }
  const ProcessResult r = run_qpriod({"backup", "--check", foreign.string()});
  EXPECT_EQ(r.exit_code, 1) << text_of(r);
  EXPECT_NE(r.output.find("not a qprio database"), std::string::npos) << r.output;
  const ProcessResult copy = run_qpriod({"backup", "--db", foreign.string(), "--to", dir.file("x.db").string()});
  EXPECT_EQ(copy.exit_code, 1) << text_of(copy);
  EXPECT_FALSE(fs::exists(dir.file("x.db")));

  Daemon daemon;
  ASSERT_EQ(daemon.stop(), 0);
  {
    qprio::store::Connection c(daemon.db_path(), qprio::store::ConnectionOptions{});
    c.exec("PRAGMA user_version = 999");
  }
  const ProcessResult newer = run_qpriod({"backup", "--check", daemon.db_path().string()});
  EXPECT_EQ(newer.exit_code, 1) << text_of(newer);
  EXPECT_NE(newer.output.find("newer"), std::string::npos) << newer.output;
}

TEST(DaemonBackup, UsageErrors) {
  TempDir dir;
  EXPECT_EQ(run_qpriod({"backup"}).exit_code, 2);
  EXPECT_EQ(run_qpriod({"backup", "--to", dir.file("b.db").string(), "--check", dir.file("b.db").string()}).exit_code,
            2);
  const ProcessResult missing = run_qpriod({"backup", "--db", dir.file("none.db").string(), "--to", dir.file("b.db").string()});
  EXPECT_EQ(missing.exit_code, 1) << text_of(missing);
  EXPECT_NE(missing.output.find("none.db"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(dir.file("none.db")));  // a backup never creates the database it reads

  Daemon daemon;
  const ProcessResult self = run_qpriod({"backup", "--db", daemon.db_path().string(), "--to", daemon.db_path().string()});
  EXPECT_EQ(self.exit_code, 1) << text_of(self);
  EXPECT_NE(self.output.find("overwrite the database"), std::string::npos) << self.output;
  const ProcessResult help = run_qpriod({"backup", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--check"), std::string::npos) << help.output;
  EXPECT_NE(run_qpriod({"--help"}).output.find("qpriod backup"), std::string::npos);
}

}  // namespace
