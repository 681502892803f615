#include "core/tcp/prioritizer.h"

#include <algorithm>
#include <chrono>

#include "core/tcp/history_rules.h"
#include "core/tcp/pairwise_agent.h"

namespace qprio::tcp {

Prioritizer::Prioritizer(AgentConfig config) : model_(AgentModel::fresh(config)) {}

double Prioritizer::cold_duration() const noexcept {
  // A new test is assumed as long as the average known test: neither favoured nor punished by duration.
  return known_count_ == 0 ? 0.0 : duration_sum_ / static_cast<double>(known_count_);
}

std::vector<std::size_t> Prioritizer::rank(std::span<const std::string> tests) const {
  const double eps = smith_eps(median_duration_);
  std::vector<TestView> views;
  views.reserve(tests.size());
  const double cold = cold_duration();
  const FailurePrior prior = model_.failure_prior();
  for (const auto& name : tests) {
    const TestHistory* h = history(name);
    const double d = h != nullptr && h->known() ? h->median_recent_duration() : cold;  // = expected_duration
    views.push_back(TestView::of(h, d, eps, name, prior));
  }
  return rank_views(model_, views);
}

LearnReport Prioritizer::learn(std::span<const MergedResult> cycle) {
  const auto start = std::chrono::steady_clock::now();
  LearnReport report;
  const double eps = smith_eps(median_duration_), cold = cold_duration();
  const FailurePrior prior = model_.failure_prior();
  std::vector<TestView> views;
  std::vector<RankedOutcome> outcomes;
  views.reserve(cycle.size());
  outcomes.reserve(cycle.size());
  // One lookup per entry, kept for the history update below (map nodes never move).
  std::vector<TestHistory*> found(cycle.size(), nullptr);
  for (std::size_t k = 0; k < cycle.size(); ++k) {
    const MergedResult& r = cycle[k];
    if (auto it = histories_.find(r.test); it != histories_.end()) found[k] = &it->second;
    // The same fields TestHistory::observe reads, so training and the histories agree on every verdict.
    if (r.skipped()) continue;
    const bool failed = r.failed();
    const TestHistory* h = found[k];
    views.push_back(
        TestView::of(h, h != nullptr && h->known() ? h->median_recent_duration() : cold, eps, r.test, prior));
    outcomes.push_back({failed, r.duration});
    report.failures += failed ? 1 : 0;
  }
  report.ranked_tests = views.size();
  report.pairs_trained = train_on_cycle(model_, views, outcomes, cycles_seen_);

  for (std::size_t k = 0; k < cycle.size(); ++k) {
    const MergedResult& r = cycle[k];
    if (found[k] == nullptr) {
      // A name twice in one cycle: the second entry finds the node the first created.
      auto it = histories_.find(r.test);
      if (it == histories_.end()) it = histories_.emplace(r.test, TestHistory{}).first;
      found[k] = &it->second;
    }
    TestHistory& h = *found[k];
    if (h.known())
      duration_sum_ -= h.median_recent_duration();
    else if (!r.skipped())
      ++known_count_;
    h.observe(r, cycles_seen_);
    if (h.known()) duration_sum_ += h.median_recent_duration();
  }
  ++cycles_seen_;
  update_median();
  report.train_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return report;
}

double Prioritizer::expected_duration(std::string_view test) const {
  const TestHistory* h = history(test);
  return h != nullptr && h->known() ? h->median_recent_duration() : cold_duration();
}

const TestHistory* Prioritizer::history(std::string_view test) const {
  auto it = histories_.find(test);
  return it == histories_.end() ? nullptr : &it->second;
}

std::size_t Prioritizer::known_tests() const noexcept { return known_count_; }

std::uint64_t Prioritizer::cycles_seen() const noexcept { return cycles_seen_; }

std::size_t Prioritizer::memory_bytes() const noexcept {
  // One hash node per history (next pointer, cached hash, key, value) plus its bucket slot.
  constexpr std::size_t kNode = sizeof(void*) + sizeof(std::size_t) + sizeof(std::string) + sizeof(TestHistory);
  std::size_t bytes = sizeof(*this) + histories_.bucket_count() * sizeof(void*);
  for (const auto& [name, h] : histories_) {
    bytes += kNode;
    if (name.capacity() > 15) bytes += name.capacity() + 1;  // beyond the small-string buffer
    bytes += h.features.capacity() * sizeof(FeatureList::value_type);
    for (const auto& [key, value] : h.features)
      if (key.capacity() > 15) bytes += key.capacity() + 1;
  }
  bytes += model_.states.memory_bytes();
  return bytes;
}
const AgentModel& Prioritizer::model() const noexcept { return model_; }
const AgentConfig& Prioritizer::config() const noexcept { return model_.config; }

double Prioritizer::median_expected_duration() const noexcept { return median_duration_; }

void Prioritizer::update_median() {
  std::vector<double> d;
  d.reserve(known_count_);
  for (const auto& [name, h] : histories_)
    if (h.known()) d.push_back(h.median_recent_duration());
  if (d.empty()) {
    median_duration_ = 0.0;
    return;
  }
  // Upper median: one element, no interpolation; only a scale for eps.
  auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  median_duration_ = *mid;
}

void Prioritizer::recount() {
  duration_sum_ = 0.0;
  known_count_ = 0;
  for (const auto& [name, h] : histories_) {
    if (!h.known()) continue;
    ++known_count_;
    duration_sum_ += h.median_recent_duration();
  }
  update_median();
}

Prioritizer Prioritizer::restore(AgentModel model, std::vector<std::pair<std::string, TestHistory>> histories,
                                 std::uint64_t cycles_seen) {
  model.config.validate();
  if (model.encoding_version != kEncodingVersion)
    throw DecodeError(DecodeError::Kind::wrong_version, "model was trained on another state encoding");
  Prioritizer p(model.config);
  p.model_ = std::move(model);
  for (auto& [name, h] : histories) p.histories_.insert_or_assign(std::move(name), std::move(h));
  p.cycles_seen_ = cycles_seen;
  p.recount();
  return p;
}

}  // namespace qprio::tcp
