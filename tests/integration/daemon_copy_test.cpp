// `qpriod copy` moves a database between backends: a SQLite database a daemon wrote, copied to
// PostgreSQL and from there into a new SQLite file, is served by daemons on the copies with the same
// answers (project, evaluations, per-test views, the order prioritize gives); a copy into a database
// that holds projects is refused with exit status 1, and bad usage is exit status 2.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "tests/support/daemon.h"
#include "tests/support/postgres_cluster.h"
#include "tests/support/temp_dir.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;
using qprio::testing::PostgresCluster;
using qprio::testing::run_qpriod;

namespace {

std::string numbered(const char* prefix, int i) { return std::string(prefix).append(std::to_string(i)); }

json cycle_body(int c) {
  json results = json::array();
  for (int k = 0; k < 12; ++k) {
    const bool failed = (k * 3 + c) % 5 == 0;
    results.push_back({{"test", numbered("t", k)}, {"verdict", failed ? "failed" : "passed"}, {"duration", 0.25 + k % 4}});
  }
  return {{"cycle", numbered("c", c)}, {"results", std::move(results)}, {"revision", numbered("r", c / 2)}};
}

// What a client sees of project p.
json answers(const Daemon& daemon) {
  auto cli = daemon.client();
  json out;
  for (const char* path : {"/api/v1/projects/p", "/api/v1/projects/p/evaluation?limit=100", "/api/v1/projects/p/tests",
                           "/api/v1/projects/p/flaky", "/api/v1/projects/p/cycles/c3"}) {
    const auto res = cli.Get(path);
    EXPECT_TRUE(res && res->status == 200) << path;
    if (res) out[path] = json::parse(res->body);
  }
  json names = json::array();
  for (int k = 0; k < 12; ++k) names.push_back(numbered("t", k));
  const auto ranked = cli.Post("/api/v1/projects/p/prioritize", json{{"tests", names}}.dump(), "application/json");
  EXPECT_TRUE(ranked && ranked->status == 200);
  if (ranked) out["order"] = json::parse(ranked->body)["order"];
  return out;
}

TEST(QpriodCopy, SqliteToPostgresToSqliteServesTheSameAnswers) {
  qprio::testing::TempDir dir;
  json original;
  std::string source;
  {
    Daemon daemon;
    auto cli = daemon.client();
    for (int c = 0; c < 8; ++c) {
      ASSERT_EQ(cli.Post("/api/v1/projects/p/cycles", cycle_body(c).dump(), "application/json")->status, 201);
    }
    ASSERT_EQ(cli.Post("/api/v1/projects/p/prioritize", json{{"tests", json::array({"t1", "t2"})}, {"cycle", "c8"}}.dump(),
                       "application/json")
                  ->status,
              200);
    original = answers(daemon);
    daemon.stop();
    source = dir.file("source.db").string();
    std::filesystem::copy_file(daemon.db_path(), source);
  }
  const std::string postgres = PostgresCluster::shared().create_database();
  const auto there = run_qpriod({"copy", "--from", source, "--to", postgres});
  ASSERT_EQ(there.exit_code, 0) << there.output;
  EXPECT_NE(there.output.find("copied 1 projects and 8 cycles"), std::string::npos) << there.output;
  {
    Daemon on_postgres(DaemonOptions::replica_of(postgres));
    EXPECT_EQ(answers(on_postgres), original);
  }
  const std::string back = dir.file("back.db").string();
  const auto home = run_qpriod({"copy", "--from", postgres, "--to", back});
  ASSERT_EQ(home.exit_code, 0) << home.output;
  {
    DaemonOptions options;
    options.db = back;
    Daemon on_sqlite(options);
    EXPECT_EQ(answers(on_sqlite), original);
  }
  // The destination must be empty; usage errors are status 2.
  const auto again = run_qpriod({"copy", "--from", source, "--to", postgres});
  EXPECT_EQ(again.exit_code, 1) << again.output;
  EXPECT_NE(again.output.find("already holds projects"), std::string::npos) << again.output;
  EXPECT_EQ(run_qpriod({"copy", "--from", source}).exit_code, 2);
}

}  // namespace
