// Metrics: the daemon's Prometheus counters and histograms (requests by route and status, request
// latency, cycles ingested, training time) rendered in the text exposition format.
// Thread-safe: every method may be called concurrently from any worker.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>

#include "server/cache/model_cache_stats.h"

namespace qprio::server {

class Histogram {
 public:
  static constexpr std::array<double, 14> kBounds = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                                     0.1,    0.25,  0.5,    1.0,   2.5,   5.0,  10.0};
  void observe(double seconds) noexcept;
  // Appends the _bucket/_sum/_count lines; `labels` is the inner label text (may be empty).
  void render(std::string& out, std::string_view name, std::string_view labels) const;

 private:
  std::array<std::uint64_t, kBounds.size()> buckets_{};  // non-cumulative; rendered cumulative
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
};

class Metrics {
 public:
  void record_request(std::string_view route, std::string_view method, int status, double seconds);
  void record_cycle(double training_seconds);
  // Raw result rows (and the cycles they belonged to) removed by retention (--retain-cycles).
  void record_pruned(std::uint64_t rows, std::uint64_t cycles);
  // A request served on the large-request lane, after waiting this long for a lane thread.
  void record_large_request(double queued_seconds);
  // Free heap handed back to the kernel because more than --heap-retain-mib was held.
  void record_heap_release();
  // database_bytes is sampled by the caller at scrape time (file size of the db and its WAL); empty
  // when it could not be read, and then the gauge has no sample (the caller logs why). heap_free_bytes
  // likewise (server/runtime/heap_policy.h).
  std::string render(std::optional<std::uint64_t> database_bytes, const ModelCacheStats& cache,
                     std::size_t heap_free_bytes) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::tuple<std::string, std::string, int>, std::uint64_t> requests_;
  std::map<std::string, Histogram, std::less<>> latency_;
  std::uint64_t cycles_ = 0;
  std::uint64_t pruned_rows_ = 0;
  std::uint64_t pruned_cycles_ = 0;
  std::uint64_t heap_releases_ = 0;
  Histogram large_request_queue_;
  Histogram training_;
};

}  // namespace qprio::server
