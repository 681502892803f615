#include "server/runtime/metrics.h"

#include <fmt/format.h>

#include "server/runtime/build_info.h"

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

namespace {

// The HELP and TYPE lines of one metric family: the one place the exposition format's header is written.
void family(std::string& out, std::string_view name, std::string_view type, std::string_view help) {
  out += fmt::format("# HELP {} {}\n# TYPE {} {}\n", name, help, name, type);
}

// A family of one unlabelled sample.
void scalar(std::string& out, std::string_view name, std::string_view type, std::string_view help,
            std::uint64_t value) {
  family(out, name, type, help);
  out += fmt::format("{} {}\n", name, value);
}

}  // namespace

std::string Metrics::render(std::optional<std::uint64_t> database_bytes, const ModelCacheStats& cache,
                            std::size_t heap_free_bytes) const {
  std::string out;
  out.reserve(4096);
  std::lock_guard lock(mutex_);
  family(out, "qpriod_build_info", "gauge", "Build of the running daemon.");
  out += fmt::format("qpriod_build_info{{version=\"{}\"}} 1\n", version());
  family(out, "qpriod_http_requests_total", "counter", "HTTP requests answered, by route template, method and status.");
  for (const auto& [key, count] : requests_) {
    const auto& [route, method, status] = key;
    out += fmt::format("qpriod_http_requests_total{{route=\"{}\",method=\"{}\",status=\"{}\"}} {}\n", route,
                       method, status, count);
  }
  family(out, "qpriod_http_request_duration_seconds", "histogram", "Time from routing to the response, by route.");
  for (const auto& [route, histogram] : latency_) {
    histogram.render(out, "qpriod_http_request_duration_seconds", fmt::format("route=\"{}\"", route));
  }
  scalar(out, "qpriod_cycles_ingested_total", "counter", "CI cycles stored and trained on.", cycles_);
  family(out, "qpriod_training_seconds", "histogram", "Time spent training the agent on one cycle.");
  training_.render(out, "qpriod_training_seconds", "");
  family(out, "qpriod_database_size_bytes", "gauge", "Size of the SQLite database file plus its WAL.");
  if (database_bytes) out += fmt::format("qpriod_database_size_bytes {}\n", *database_bytes);
  scalar(out, "qpriod_results_pruned_total", "counter", "Raw result rows removed by retention (--retain-cycles).",
         pruned_rows_);
  scalar(out, "qpriod_cycles_pruned_total", "counter",
         "Cycles whose raw results retention removed (their counts, evaluation, histories and model stay).",
         pruned_cycles_);
  scalar(out, "qpriod_projects_cached", "gauge", "Projects whose model is held in memory.", cache.projects);
  scalar(out, "qpriod_model_cache_bytes", "gauge", "Approximate heap bytes of the cached project models.", cache.bytes);
  scalar(out, "qpriod_model_cache_max_bytes", "gauge", "The cache bound (--cache-mib); 0 means unbounded.",
         cache.max_bytes);
  scalar(out, "qpriod_model_cache_hits_total", "counter", "Model lookups served from memory.", cache.hits);
  scalar(out, "qpriod_model_cache_misses_total", "counter", "Model lookups that loaded from the database.",
         cache.misses);
  scalar(out, "qpriod_model_cache_evictions_total", "counter",
         "Least recently used models dropped to stay under the bound.", cache.evictions);
  family(out, "qpriod_large_request_queue_seconds", "histogram",
         "Time a request with a large body waited for a thread of the large-request lane (--large-request-threads);"
         " its _count is the number of such requests.");
  large_request_queue_.render(out, "qpriod_large_request_queue_seconds", "");
  scalar(out, "qpriod_heap_free_bytes", "gauge", "Heap memory the allocator holds free for the next requests.",
         heap_free_bytes);
  scalar(out, "qpriod_heap_releases_total", "counter",
         "Times more than --heap-retain-mib was free and all of it went back to the kernel.", heap_releases_);
  return out;
}

}  // namespace qprio::server
