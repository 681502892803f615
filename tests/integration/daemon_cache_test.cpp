// The bounded model cache through a real daemon: with --cache-mib 1 and projects that do not all fit,
// least recently used models are evicted (counted in /metrics), an evicted project is served again from
// the store with the same order as before, and the bound shows in /metrics.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;
using qprio::testing::metric_value;

namespace {

// A cycle of `n` tests of which every 7th fails, durations varying, so each project has a trained model.
json cycle(const std::string& id, int n, int seed) {
  json results = json::array();
  for (int k = 0; k < n; ++k) {
    const bool failed = (k + seed) % 7 == 0;
    results.push_back({{"test", std::string("suite").append(std::to_string(k % 13)).append(".case").append(std::to_string(k))},
                       {"verdict", failed ? "failed" : "passed"},
                       {"duration", 0.01 * static_cast<double>((k * 31 + seed) % 97)}});
  }
  return {{"cycle", id}, {"results", std::move(results)}};
}

std::vector<std::string> order_of(httplib::Client& cli, const std::string& project) {
  auto res = cli.Get("/api/v1/projects/" + project + "/prioritize");
  EXPECT_TRUE(res);
  if (!res) return {};
  EXPECT_EQ(res->status, 200) << res->body;
  return json::parse(res->body).at("order").get<std::vector<std::string>>();
}

}  // namespace

TEST(DaemonModelCache, EvictedProjectsAreServedAgainWithTheSameOrder) {
  Daemon daemon(DaemonOptions::with_args({"--cache-mib", "1"}));
  auto cli = daemon.client();
  cli.set_read_timeout(std::chrono::seconds(60));
  constexpr int kProjects = 12;  // 2,000 tests each: well over 1 MiB together
  std::map<std::string, std::vector<std::string>> before;
  for (int p = 0; p < kProjects; ++p) {
    const std::string project = std::string("p").append(std::to_string(p));
    for (int c = 0; c < 2; ++c) {
      auto res = cli.Post("/api/v1/projects/" + project + "/cycles", cycle(std::to_string(c), 2000, p + c).dump(), "application/json");
      ASSERT_TRUE(res);
      ASSERT_EQ(res->status, 201) << res->body;
    }
    before[project] = order_of(cli, project);
    ASSERT_EQ(before[project].size(), 2000u);
  }
  EXPECT_GT(metric_value(cli, "qpriod_model_cache_evictions_total"), 0u);
  EXPECT_LT(metric_value(cli, "qpriod_projects_cached"), static_cast<std::uint64_t>(kProjects));
  EXPECT_EQ(metric_value(cli, "qpriod_model_cache_max_bytes"), 1024u * 1024u);
  const std::uint64_t misses = metric_value(cli, "qpriod_model_cache_misses_total");
  // The first project was evicted long ago: it is loaded again, and its order is what it was.
  for (const auto& [project, order] : before) EXPECT_EQ(order_of(cli, project), order) << project;
  EXPECT_GT(metric_value(cli, "qpriod_model_cache_misses_total"), misses);
}

TEST(DaemonModelCache, ZeroMeansUnbounded) {
  Daemon daemon(DaemonOptions::with_args({"--cache-mib", "0"}));
  auto cli = daemon.client();
  for (int p = 0; p < 3; ++p) {
    auto res = cli.Post("/api/v1/projects/q" + std::to_string(p) + "/cycles", cycle("1", 500, p).dump(), "application/json");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 201);
  }
  EXPECT_EQ(metric_value(cli, "qpriod_projects_cached"), 3u);
  EXPECT_EQ(metric_value(cli, "qpriod_model_cache_evictions_total"), 0u);
  EXPECT_EQ(metric_value(cli, "qpriod_model_cache_max_bytes"), 0u);
}

TEST(DaemonModelCache, ABadCacheBoundIsRefusedAtStart) {
  for (const char* bad : {"-1", "x", "2000000000"}) {
    const auto result = qprio::testing::run_qpriod({"--cache-mib", bad, "--listen", "127.0.0.1:0"});
    EXPECT_EQ(result.exit_code, 2) << bad << ": " << result.output;
    EXPECT_NE(result.output.find("--cache-mib"), std::string::npos) << result.output;
  }
}
