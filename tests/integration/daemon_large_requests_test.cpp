// Large requests through a real daemon: bodies of 256 KiB or more are served on the large-request lane
// (counted by qpriod_large_request_queue_seconds_count; small ones are not), a large body read in pieces
// and one sent whole give the same answers, the answers do not depend on how many lane threads there are,
// and the heap bound shows in /metrics: with --heap-retain-mib 0 every large request hands the free heap
// back, with the default a single one does not.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "server/http/large_request_lane.h"
#include "tests/support/daemon.h"
#include "tests/support/sanitizers.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;
using qprio::testing::metric_value;

namespace {

std::string test_name(int k) {
  std::string name("com.example.suite");
  name.append(std::to_string(k % 37)).append(".LargeRequestCase").append(std::to_string(k));
  return name;
}

// `n` tests, every 11th failing: about 100 bytes per result.
std::string cycle_body(const std::string& id, int n, int seed) {
  json results = json::array();
  for (int k = 0; k < n; ++k) {
    results.push_back({{"test", test_name(k)},
                       {"verdict", (k + seed) % 11 == 0 ? "failed" : "passed"},
                       {"duration", 0.01 * static_cast<double>((k * 17 + seed) % 89 + 1)}});
  }
  return json{{"cycle", id}, {"results", std::move(results)}}.dump();
}

std::string prioritize_body(int n) {
  std::vector<std::string> names;
  for (int k = 0; k < n; ++k) names.push_back(test_name(k));
  return json{{"tests", names}}.dump();
}

constexpr int kLargeCycleTests = 8000;

// Posts three large cycles and one small one, asks for a large prioritize; returns the answers' orders.
std::vector<std::string> drive(httplib::Client& cli) {
  for (int c = 0; c < 3; ++c) {
    const std::string body = cycle_body(std::string("c").append(std::to_string(c)), kLargeCycleTests, c);
    EXPECT_GE(body.size(), qprio::server::kLargeBodyBytes);
    auto res = cli.Post("/api/v1/projects/big/cycles", body, "application/json");
    EXPECT_TRUE(res);
    if (res) {
      EXPECT_EQ(res->status, 201) << res->body;
    }
  }
  auto small = cli.Post("/api/v1/projects/small/cycles", cycle_body("s0", 20, 1), "application/json");
  EXPECT_TRUE(small);
  if (small) {
    EXPECT_EQ(small->status, 201) << small->body;
  }
  const std::string body = prioritize_body(kLargeCycleTests);
  EXPECT_GE(body.size(), qprio::server::kLargeBodyBytes);
  auto res = cli.Post("/api/v1/projects/big/prioritize", body, "application/json");
  EXPECT_TRUE(res);
  if (!res) return {};
  EXPECT_EQ(res->status, 200) << res->body;
  return json::parse(res->body).at("order").get<std::vector<std::string>>();
}

}  // namespace

TEST(DaemonLargeRequests, LargeBodiesAreServedOnTheLaneAndSmallOnesAreNot) {
  Daemon daemon;
  auto cli = daemon.client();
  cli.set_read_timeout(std::chrono::seconds(120));
  EXPECT_EQ(metric_value(cli, "qpriod_large_request_queue_seconds_count"), 0);
  const auto order = drive(cli);
  EXPECT_EQ(order.size(), static_cast<std::size_t>(kLargeCycleTests));
  EXPECT_EQ(metric_value(cli, "qpriod_large_request_queue_seconds_count"), 4);  // three cycles and the prioritize
}

TEST(DaemonLargeRequests, TheAnswersDoNotDependOnTheLaneThreadsOrOnChunkedBodies) {
  std::vector<std::string> one_thread;
  {
    Daemon daemon(DaemonOptions::with_args({"--large-request-threads", "1"}));
    auto cli = daemon.client();
    cli.set_read_timeout(std::chrono::seconds(120));
    one_thread = drive(cli);
  }
  Daemon daemon(DaemonOptions::with_args({"--large-request-threads", "3"}));
  auto cli = daemon.client();
  cli.set_read_timeout(std::chrono::seconds(120));
  EXPECT_EQ(drive(cli), one_thread);
  // The same prioritize sent chunked (no Content-Length, so not read into a mapping) answers the same.
  const std::string body = prioritize_body(kLargeCycleTests);
  auto res = cli.Post(
      "/api/v1/projects/big/prioritize",
      [&body](std::size_t offset, httplib::DataSink& sink) {
        const std::size_t n = std::min<std::size_t>(65536, body.size() - offset);
        sink.write(body.data() + offset, n);
        if (offset + n == body.size()) sink.done();
        return true;
      },
      "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(res->body).at("order").get<std::vector<std::string>>(), one_thread);
  EXPECT_EQ(metric_value(cli, "qpriod_large_request_queue_seconds_count"), 5);
}

TEST(DaemonLargeRequests, WithNothingRetainedEveryLargeRequestReleasesTheFreeHeap) {
  if (qprio::testing::kSanitizerAllocator) GTEST_SKIP() << "the sanitizer's allocator, not glibc's";
  Daemon daemon(DaemonOptions::with_args({"--heap-retain-mib", "0"}));
  auto cli = daemon.client();
  cli.set_read_timeout(std::chrono::seconds(120));
  drive(cli);
  EXPECT_GE(metric_value(cli, "qpriod_heap_releases_total"), 4);
  EXPECT_GE(metric_value(cli, "qpriod_heap_free_bytes"), 0);
}

TEST(DaemonLargeRequests, TheDefaultBoundKeepsOneLargeRequestsMemory) {
  if (qprio::testing::kSanitizerAllocator) GTEST_SKIP() << "the sanitizer's allocator, not glibc's";
  Daemon daemon;
  auto cli = daemon.client();
  cli.set_read_timeout(std::chrono::seconds(120));
  auto res = cli.Post("/api/v1/projects/big/cycles", cycle_body("c0", kLargeCycleTests, 0), "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 201) << res->body;
  EXPECT_EQ(metric_value(cli, "qpriod_heap_releases_total"), 0);
  EXPECT_GT(metric_value(cli, "qpriod_heap_free_bytes"), 0);
}
