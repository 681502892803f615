#include "core/tcp/test_history.h"

#include <algorithm>
#include <bit>

#include "core/tcp/byte_codec.h"

namespace qprio::tcp {

void TestHistory::observe(const MergedResult& result, std::uint64_t cycle) {
  for (const auto& feature : result.features) {
    // Not a structured binding: clang 14 (the fuzz and sanitizer builds) cannot capture one in a lambda.
    const std::string& name = feature.first;
    const double value = feature.second;
    auto it = std::find_if(features.begin(), features.end(), [&](const auto& f) { return f.first == name; });
    if (it == features.end())
      features.emplace_back(name, value);
    else
      it->second = value;
  }
  if (!result.file.empty() && result.file != file) file = result.file;
  last_result_cycle = cycle;
  if (result.skipped()) {
    ++skips;
    return;
  }
  const bool failed = result.failed();
  if (runs == 0) {
    first_cycle = cycle;
    streak = 1;
    ewma_duration = result.duration;
  } else {
    if (failed != last_failed()) {
      ++flips;
      streak = 1;
    } else {
      ++streak;
    }
    ewma_duration = kDurationSmoothing * result.duration + (1.0 - kDurationSmoothing) * ewma_duration;
  }
  recent_durations[runs % 3] = result.duration;
  ++runs;
  last_cycle = cycle;
  verdict_bits = (verdict_bits << 1) | (failed ? 1u : 0u);
  decayed_failures = kFailureDecay * decayed_failures + (failed ? 1.0 : 0.0);
  decayed_runs = kFailureDecay * decayed_runs + 1.0;
  errors += result.verdict == Verdict::error ? 1u : 0u;
  if (failed) {
    ++failures;
    last_failure_cycle = cycle;
    last_failure_run = runs;
  }
  const bool fault = result.real_failure();
  fault_bits = (fault_bits << 1) | (fault ? 1u : 0u);
  decayed_faults = kFailureDecay * decayed_faults + (fault ? 1.0 : 0.0);
  if (fault) last_fault_run = runs;
  flaky_runs += result.flaky ? 1u : 0u;
  flaky_failures += result.flaky && failed ? 1u : 0u;
  last_duration = result.duration;
}

std::uint32_t TestHistory::failures_in_last(unsigned k) const noexcept {
  const std::uint64_t mask = k >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << k) - 1);
  return static_cast<std::uint32_t>(std::popcount(verdict_bits & mask));
}

std::uint32_t TestHistory::faults_in_last(unsigned k) const noexcept {
  const std::uint64_t mask = k >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << k) - 1);
  return static_cast<std::uint32_t>(std::popcount(fault_bits & mask));
}

std::optional<std::uint32_t> TestHistory::runs_since_fault() const noexcept {
  if (!last_fault_run) return std::nullopt;
  return runs - *last_fault_run + 1;
}

std::optional<std::uint32_t> TestHistory::runs_since_failure() const noexcept {
  if (!last_failure_run) return std::nullopt;
  return runs - *last_failure_run + 1;
}

std::optional<std::uint64_t> TestHistory::cycles_since_failure(std::uint64_t now) const noexcept {
  if (!last_failure_cycle) return std::nullopt;
  return now - *last_failure_cycle;
}

double TestHistory::median_recent_duration() const noexcept {
  if (runs == 0) return 0.0;
  if (runs == 1) return recent_durations[0];
  if (runs == 2) return 0.5 * (recent_durations[0] + recent_durations[1]);
  const double a = recent_durations[0], b = recent_durations[1], c = recent_durations[2];
  return std::max(std::min(a, b), std::min(std::max(a, b), c));
}

double TestHistory::failure_rate(double prior, double prior_weight) const noexcept {
  return (decayed_failures + prior * prior_weight) / (decayed_runs + prior_weight);
}

std::optional<double> TestHistory::feature(std::string_view name) const noexcept {
  for (const auto& [n, v] : features)
    if (n == name) return v;
  return std::nullopt;
}

std::vector<std::uint8_t> TestHistory::to_bytes() const {
  ByteWriter w;
  w.u8(kFormatVersion);
  w.u32(runs);
  w.u32(failures);
  w.u32(flips);
  w.u32(flaky_runs);
  w.u32(flaky_failures);
  w.u32(streak);
  w.u32(skips);
  w.u64(verdict_bits);
  w.u64(first_cycle);
  w.u64(last_cycle);
  w.u8(last_failure_cycle.has_value());
  w.u64(last_failure_cycle.value_or(0));
  w.u8(last_failure_run.has_value());
  w.u32(last_failure_run.value_or(0));
  w.f64(decayed_failures);
  w.f64(decayed_runs);
  w.f64(last_duration);
  w.f64(ewma_duration);
  for (double d : recent_durations) w.f64(d);
  w.u64(fault_bits);
  w.u8(last_fault_run.has_value());
  w.u32(last_fault_run.value_or(0));
  w.f64(decayed_faults);
  w.u8(last_result_cycle.has_value());
  w.u64(last_result_cycle.value_or(0));
  w.u64(features.size());
  for (const auto& [name, value] : features) {
    w.str(name);
    w.f64(value);
  }
  w.str(file);
  w.u32(errors);
  return std::move(w).take();
}

TestHistory TestHistory::from_bytes(std::span<const std::uint8_t> bytes) {
  ByteReader r(bytes, "test history");
  const std::uint8_t version = r.u8();
  if (version < 1 || version > kFormatVersion) r.fail(DecodeError::Kind::wrong_version, "unsupported version");
  TestHistory h;
  h.runs = r.u32();
  h.failures = r.u32();
  h.flips = r.u32();
  h.flaky_runs = r.u32();
  if (version >= 2) h.flaky_failures = r.u32();
  h.streak = r.u32();
  h.skips = r.u32();
  h.verdict_bits = r.u64();
  h.first_cycle = r.u64();
  h.last_cycle = r.u64();
  const bool has_lfc = r.u8() != 0;
  const std::uint64_t lfc = r.u64();
  if (has_lfc) h.last_failure_cycle = lfc;
  const bool has_lfr = r.u8() != 0;
  const std::uint32_t lfr = r.u32();
  if (has_lfr) h.last_failure_run = lfr;
  h.decayed_failures = r.f64();
  h.decayed_runs = r.f64();
  h.last_duration = r.f64();
  h.ewma_duration = r.f64();
  for (double& d : h.recent_durations) d = r.f64();
  bool has_lfau = has_lfr;
  std::uint32_t lfau = lfr;
  if (version >= 3) {
    h.fault_bits = r.u64();
    has_lfau = r.u8() != 0;
    lfau = r.u32();
    h.decayed_faults = r.f64();
    const bool has_lrc = r.u8() != 0;
    const std::uint64_t lrc = r.u64();
    if (has_lrc) h.last_result_cycle = lrc;
  } else {
    h.fault_bits = h.verdict_bits;
    h.decayed_faults = h.decayed_failures;
    if (h.runs > 0) h.last_result_cycle = h.last_cycle;
  }
  if (has_lfau) h.last_fault_run = lfau;
  const std::size_t n = r.count(12);
  h.features.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::string name = r.str();
    const double value = r.f64();
    h.features.emplace_back(std::move(name), value);
  }
  if (version >= 4) h.file = r.str();
  if (version >= 5) h.errors = r.u32();
  r.expect_end();
  if (h.failures > h.runs || h.errors > h.failures || h.flips > h.runs || (h.runs > 0 && h.streak == 0) || h.flaky_failures > h.failures ||
      h.flaky_failures > h.flaky_runs ||
      (has_lfr && (lfr == 0 || lfr > h.runs)) || (has_lfau && (lfau == 0 || lfau > h.runs || !has_lfr)) ||
      (h.fault_bits & ~h.verdict_bits) != 0 ||
      (h.runs > 0 && (!h.last_result_cycle || *h.last_result_cycle < h.last_cycle)))
    r.fail(DecodeError::Kind::corrupt, "inconsistent counters");
  return h;
}

}  // namespace qprio::tcp
