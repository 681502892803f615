#include "server/metrics.h"

#include <fmt/format.h>

#include "server/build_info.h"

namespace qprio::server {

void Histogram::observe(double seconds) noexcept {
  for (std::size_t i = 0; i < kBounds.size(); ++i) {
    if (seconds <= kBounds[i]) {
      ++buckets_[i];
      break;
    }
  }
  ++count_;
  sum_ += seconds;
}

void Histogram::render(std::string& out, std::string_view name, std::string_view labels) const {
  const std::string sep = labels.empty() ? "" : ",";
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < kBounds.size(); ++i) {
    cumulative += buckets_[i];
    out += fmt::format("{}_bucket{{{}{}le=\"{}\"}} {}\n", name, labels, sep, kBounds[i], cumulative);
  }
  out += fmt::format("{}_bucket{{{}{}le=\"+Inf\"}} {}\n", name, labels, sep, count_);
  const std::string braces = labels.empty() ? "" : fmt::format("{{{}}}", labels);
  out += fmt::format("{}_sum{} {}\n", name, braces, sum_);
  out += fmt::format("{}_count{} {}\n", name, braces, count_);
}

void Metrics::record_request(std::string_view route, std::string_view method, int status, double seconds) {
  std::lock_guard lock(mutex_);
  ++requests_[std::make_tuple(std::string(route), std::string(method), status)];
  auto it = latency_.find(route);
  if (it == latency_.end()) it = latency_.emplace(std::string(route), Histogram{}).first;
  it->second.observe(seconds);
}

void Metrics::record_cycle(double training_seconds) {
  std::lock_guard lock(mutex_);
  ++cycles_;
  training_.observe(training_seconds);
}

void Metrics::record_pruned(std::uint64_t rows, std::uint64_t cycles) {
  std::lock_guard lock(mutex_);
  pruned_rows_ += rows;
  pruned_cycles_ += cycles;
}

void Metrics::record_large_request(double queued_seconds) {
  std::lock_guard lock(mutex_);
  large_request_queue_.observe(queued_seconds);
}

void Metrics::record_heap_release() {
  std::lock_guard lock(mutex_);
  ++heap_releases_;
}

std::string Metrics::render(std::optional<std::uint64_t> database_bytes, const ModelCacheStats& cache,
                            std::size_t heap_free_bytes) const {
  std::string out;
  out.reserve(4096);
  std::lock_guard lock(mutex_);
  out += "# HELP qpriod_build_info Build of the running daemon.\n# TYPE qpriod_build_info gauge\n";
  out += fmt::format("qpriod_build_info{{version=\"{}\"}} 1\n", version());
  out += "# HELP qpriod_http_requests_total HTTP requests answered, by route template, method and status.\n";
  out += "# TYPE qpriod_http_requests_total counter\n";
  for (const auto& [key, count] : requests_) {
    const auto& [route, method, status] = key;
    out += fmt::format("qpriod_http_requests_total{{route=\"{}\",method=\"{}\",status=\"{}\"}} {}\n", route,
                       method, status, count);
  }
  out += "# HELP qpriod_http_request_duration_seconds Time from routing to the response, by route.\n";
  out += "# TYPE qpriod_http_request_duration_seconds histogram\n";
  for (const auto& [route, histogram] : latency_) {
    histogram.render(out, "qpriod_http_request_duration_seconds", fmt::format("route=\"{}\"", route));
  }
  out += "# HELP qpriod_cycles_ingested_total CI cycles stored and trained on.\n";
  out += "# TYPE qpriod_cycles_ingested_total counter\n";
  out += fmt::format("qpriod_cycles_ingested_total {}\n", cycles_);
  out += "# HELP qpriod_training_seconds Time spent training the agent on one cycle.\n";
  out += "# TYPE qpriod_training_seconds histogram\n";
  training_.render(out, "qpriod_training_seconds", "");
  out += "# HELP qpriod_database_size_bytes Size of the SQLite database file plus its WAL.\n";
  out += "# TYPE qpriod_database_size_bytes gauge\n";
  if (database_bytes) out += fmt::format("qpriod_database_size_bytes {}\n", *database_bytes);
  out += "# HELP qpriod_results_pruned_total Raw result rows removed by retention (--retain-cycles).\n";
  out += "# TYPE qpriod_results_pruned_total counter\n";
  out += fmt::format("qpriod_results_pruned_total {}\n", pruned_rows_);
  out += "# HELP qpriod_cycles_pruned_total Cycles whose raw results retention removed (their counts, evaluation,"
         " histories and model stay).\n";
  out += "# TYPE qpriod_cycles_pruned_total counter\n";
  out += fmt::format("qpriod_cycles_pruned_total {}\n", pruned_cycles_);
  out += "# HELP qpriod_projects_cached Projects whose model is held in memory.\n";
  out += "# TYPE qpriod_projects_cached gauge\n";
  out += fmt::format("qpriod_projects_cached {}\n", cache.projects);
  out += "# HELP qpriod_model_cache_bytes Approximate heap bytes of the cached project models.\n";
  out += "# TYPE qpriod_model_cache_bytes gauge\n";
  out += fmt::format("qpriod_model_cache_bytes {}\n", cache.bytes);
  out += "# HELP qpriod_model_cache_max_bytes The cache bound (--cache-mib); 0 means unbounded.\n";
  out += "# TYPE qpriod_model_cache_max_bytes gauge\n";
  out += fmt::format("qpriod_model_cache_max_bytes {}\n", cache.max_bytes);
  out += "# HELP qpriod_model_cache_hits_total Model lookups served from memory.\n";
  out += "# TYPE qpriod_model_cache_hits_total counter\n";
  out += fmt::format("qpriod_model_cache_hits_total {}\n", cache.hits);
  out += "# HELP qpriod_model_cache_misses_total Model lookups that loaded from the database.\n";
  out += "# TYPE qpriod_model_cache_misses_total counter\n";
  out += fmt::format("qpriod_model_cache_misses_total {}\n", cache.misses);
  out += "# HELP qpriod_model_cache_evictions_total Least recently used models dropped to stay under the bound.\n";
  out += "# TYPE qpriod_model_cache_evictions_total counter\n";
  out += fmt::format("qpriod_model_cache_evictions_total {}\n", cache.evictions);
  out += "# HELP qpriod_large_request_queue_seconds Time a request with a large body waited for a thread of the"
         " large-request lane (--large-request-threads); its _count is the number of such requests.\n";
  out += "# TYPE qpriod_large_request_queue_seconds histogram\n";
  large_request_queue_.render(out, "qpriod_large_request_queue_seconds", "");
  out += "# HELP qpriod_heap_free_bytes Heap memory the allocator holds free for the next requests.\n";
  out += "# TYPE qpriod_heap_free_bytes gauge\n";
  out += fmt::format("qpriod_heap_free_bytes {}\n", heap_free_bytes);
  out += "# HELP qpriod_heap_releases_total Times more than --heap-retain-mib was free and all of it went back to"
         " the kernel.\n";
  out += "# TYPE qpriod_heap_releases_total counter\n";
  out += fmt::format("qpriod_heap_releases_total {}\n", heap_releases_);
  return out;
}

}  // namespace qprio::server
