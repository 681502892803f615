#include "core/tcp/prioritizer.h"

#include <algorithm>

#include "core/tcp/agent_prior.h"
#include "core/tcp/agent_ranking.h"
#include "core/tcp/history_rules.h"
#include "core/tcp/pairwise_agent.h"

namespace qprio::tcp {

Prioritizer::Prioritizer(AgentConfig config) : model_(AgentModel::fresh(config)) {}

double Prioritizer::cold_duration() const noexcept {
  // A new test is assumed as long as the average known test: neither favoured nor punished by duration.
  return known_count_ == 0 ? 0.0 : duration_sum_ / static_cast<double>(known_count_);
}

std::vector<std::size_t> Prioritizer::rank(std::span<const std::string> tests) const {
  return rank(tests, histories_of(tests));
}

namespace {
const ChangeSet kNoChange;

// What the change says of one test, as its view carries it: the level the pair state compares and the
// change-calibrated score the change prior sorts by.
void set_change(TestView& v, const ChangeSignal& signal,
                const std::array<double, AgentModel::kChangeCells>& probabilities) noexcept {
  v.change_level = change_level(signal);
  v.change_evidence = signal.co_failure + signal.names;
  v.change_score = smith_score(probabilities[change_cell(v)], v.rule.expected_duration, v.eps);
}
}  // namespace

std::vector<std::size_t> Prioritizer::rank(std::span<const std::string> tests,
                                           std::span<const TestHistory* const> found) const {
  return rank_names(tests, found, kNoChange, RankObjective::all_failures);
}

std::vector<std::size_t> Prioritizer::rank(std::span<const std::string_view> tests,
                                           std::span<const TestHistory* const> found) const {
  return rank_names(tests, found, kNoChange, RankObjective::all_failures);
}

std::vector<std::size_t> Prioritizer::rank(std::span<const std::string> tests, std::span<const TestHistory* const> found,
                                           const ChangeSet& changes, RankObjective objective) const {
  return rank_names(tests, found, changes, objective);
}

std::vector<std::size_t> Prioritizer::rank(std::span<const std::string_view> tests,
                                           std::span<const TestHistory* const> found, const ChangeSet& changes,
                                           RankObjective objective) const {
  return rank_names(tests, found, changes, objective);
}

std::vector<ChangeSignal> Prioritizer::change_signals_of(std::span<const std::string_view> tests,
                                                         std::span<const TestHistory* const> found,
                                                         const ChangeSet& changes) const {
  return signals_of(tests, found, changes);
}

template <class Name>
std::vector<ChangeSignal> Prioritizer::signals_of(std::span<const Name> tests, std::span<const TestHistory* const> found,
                                                  const ChangeSet& changes) const {
  if (changes.empty()) return std::vector<ChangeSignal>(tests.size());
  std::vector<ChangeSubject> subjects(tests.size());
  for (std::size_t i = 0; i < tests.size(); ++i) {
    const std::string_view name = tests[i];
    subjects[i] = ChangeSubject{name, found[i] ? std::string_view(found[i]->file) : std::string_view(), id_of(name),
                                name_facts_.get()};
  }
  return change_signals(changes, *evidence_, subjects);
}

template <class Name>
std::vector<std::size_t> Prioritizer::rank_names(std::span<const Name> tests, std::span<const TestHistory* const> found,
                                                 const ChangeSet& changes, RankObjective objective) const {
  if (changes.empty()) return rank_with_signals(tests, found, {}, objective);
  const std::vector<ChangeSignal> signals = signals_of(tests, found, changes);
  return rank_with_signals(tests, found, std::span<const ChangeSignal>(signals), objective);
}

template <class Name>
std::vector<TestView> Prioritizer::views_of(std::span<const Name> tests, std::span<const TestHistory* const> found,
                                            std::span<const ChangeSignal> signals) const {
  const double eps = smith_eps(median_duration_);
  std::vector<TestView> views;
  views.reserve(tests.size());
  const FailurePrior prior = model_.failure_prior();
  for (std::size_t i = 0; i < tests.size(); ++i)
    views.push_back(TestView::of(found[i], expected_duration(found[i]), eps, tests[i], prior));
  if (!signals.empty()) {
    const auto probabilities = model_.change_probabilities();
    for (std::size_t i = 0; i < views.size(); ++i) set_change(views[i], signals[i], probabilities);
  }
  return views;
}

bool Prioritizer::trailing_last(std::vector<std::size_t>& order, std::span<const TestHistory* const> found) const {
  // A scan, and a partition only when one is present (an order of tests that all ran is the agent's,
  // untouched).
  const auto trails = [&](std::size_t i) { return trails_others(found[i]); };
  if (!std::any_of(order.begin(), order.end(), trails)) return false;
  std::stable_partition(order.begin(), order.end(), [&](std::size_t i) { return !trails(i); });
  return true;
}

template <class Name>
std::vector<std::size_t> Prioritizer::rank_with_signals(std::span<const Name> tests,
                                                        std::span<const TestHistory* const> found,
                                                        std::span<const ChangeSignal> signals,
                                                        RankObjective objective) const {
  std::vector<std::size_t> order = rank_by_agent(model_, views_of(tests, found, signals), !signals.empty(), objective);
  // Tests that will not run last, in the agent's order among themselves.
  trailing_last(order, found);
  return order;
}

Prioritizer::ChangeMovedOrder Prioritizer::rank_and_compare(std::span<const std::string_view> tests,
                                                            std::span<const TestHistory* const> found,
                                                            std::span<const ChangeSignal> signals,
                                                            PriorOrders* orders) const {
  if (signals.empty()) return {rank_with_signals(tests, found, signals), false};
  PriorOrders own;
  if (orders == nullptr) orders = &own;
  orders->bind(model_.config, views_of(tests, found, signals));  // the views move in: no copy
  ChangeRanking ranked = rank_by_agent_with_change(model_, orders->views(), orders);
  const bool partitioned = trailing_last(ranked.order, found);
  // Moving the trailing tests last can make two different orders one: then the order without is ranked.
  if (ranked.moved && partitioned) ranked.moved = ranked.order != rank_with_signals(tests, found, {});
  return {std::move(ranked.order), ranked.moved};
}

bool Prioritizer::trails_others(const TestHistory* h) const noexcept {
  if (h == nullptr) return false;  // new: it may well run, and fail
  // Recorded only as skipped: known, but it will not run (skip-marked), so it is not worth a first slot.
  if (h->skipped_only()) return true;
  // An id that only ever errored (a module that failed to import, recorded under the file's id) and was
  // absent from the newest cycle: the runner no longer collects it, the file's own tests run instead.
  return h->only_errored() && h->last_result_cycle && *h->last_result_cycle + 1 < cycles_seen_;
}

std::vector<std::size_t> Prioritizer::rank(std::span<const std::string_view> tests,
                                           std::span<const TestHistory* const> found,
                                           std::span<const ChangeSignal> signals) const {
  return rank_with_signals(tests, found, signals);
}

template <class Name>
std::vector<const TestHistory*> Prioritizer::histories_of_names(std::span<const Name> tests) const {
  std::vector<const TestHistory*> found;
  found.reserve(tests.size());
  for (const Name& name : tests) found.push_back(history(name));
  return found;
}

std::vector<const TestHistory*> Prioritizer::histories_of(std::span<const std::string> tests) const {
  return histories_of_names(tests);
}

std::vector<const TestHistory*> Prioritizer::histories_of(std::span<const std::string_view> tests) const {
  return histories_of_names(tests);
}

LearnReport Prioritizer::learn(std::span<const MergedResult> cycle) { return learn(cycle, kNoChange); }

LearnReport Prioritizer::learn(std::span<const MergedResult> cycle, const ChangeSet& changes) {
  std::vector<TestId> ids;
  ids.reserve(cycle.size());
  for (const MergedResult& r : cycle) ids.push_back(id_of(r.test));
  return learn(cycle, ids, changes);
}

LearnReport Prioritizer::learn(std::span<const MergedResult> cycle, std::span<const TestId> ids) {
  return learn(cycle, ids, kNoChange);
}

std::vector<ChangeSignal> Prioritizer::cycle_change_signals(std::span<const MergedResult> cycle,
                                                            std::span<const TestId> ids,
                                                            const ChangeSet& changes) const {
  if (changes.empty()) return {};
  // The result's own file counts (a test's first result may be the first to name it).
  std::vector<ChangeSubject> subjects;
  std::vector<std::size_t> entry;  // subjects[i] is cycle[entry[i]]
  subjects.reserve(cycle.size());
  entry.reserve(cycle.size());
  for (std::size_t k = 0; k < cycle.size(); ++k) {
    const MergedResult& r = cycle[k];
    if (r.skipped()) continue;
    const TestHistory* h = history_at(ids[k]);
    const std::string_view file = !r.file.empty() ? std::string_view(r.file) : h ? std::string_view(h->file) : std::string_view();
    subjects.push_back(ChangeSubject{r.test, file, ids[k], name_facts_.get()});
    entry.push_back(k);
  }
  const std::vector<ChangeSignal> read = change_signals(changes, *evidence_, subjects);
  std::vector<ChangeSignal> signals(cycle.size());
  for (std::size_t i = 0; i < read.size(); ++i) signals[entry[i]] = read[i];
  return signals;
}

LearnReport Prioritizer::learn(std::span<const MergedResult> cycle, std::span<const TestId> ids,
                               const ChangeSet& changes) {
  if (changes.empty()) return learn(cycle, ids, changes, {});
  const std::vector<ChangeSignal> signals = cycle_change_signals(cycle, ids, changes);
  return learn(cycle, ids, changes, signals);
}

LearnReport Prioritizer::learn(std::span<const MergedResult> cycle, std::span<const TestId> ids,
                               const ChangeSet& changes, std::span<const ChangeSignal> signals, PriorOrders* orders) {
  LearnReport report;
  const double eps = smith_eps(median_duration_);
  const FailurePrior prior = model_.failure_prior();
  std::vector<TestView> views;
  std::vector<RankedOutcome> outcomes;
  views.reserve(cycle.size());
  outcomes.reserve(cycle.size());
  std::size_t unknown = 0;
  const bool with_change = !changes.empty() && !signals.empty();
  using Probabilities = decltype(model_.change_probabilities());
  const Probabilities probabilities = with_change ? model_.change_probabilities() : Probabilities{};
  for (std::size_t k = 0; k < cycle.size(); ++k) {
    const MergedResult& r = cycle[k];
    unknown += ids[k] == kUnknownTest ? 1 : 0;
    // The same fields TestHistory::observe reads, so training and the histories agree on every verdict.
    // A flaky failure trains as a pass: running it early finds no fault.
    if (r.skipped()) continue;
    const bool failed = r.real_failure();
    const TestHistory* h = history_at(ids[k]);
    views.push_back(TestView::of(h, expected_duration(h), eps, r.test, prior));
    if (with_change) set_change(views.back(), signals[k], probabilities);
    outcomes.push_back({failed, r.duration});
    report.failures += failed ? 1 : 0;
  }
  report.ranked_tests = views.size();
  report.pairs_trained = train_on_cycle(model_, views, outcomes, cycles_seen_, with_change, orders);

  // New names get the next ids (a name twice in one cycle: the second entry finds the id the first got).
  std::vector<TestId> learned(ids.begin(), ids.end());
  if (unknown > 0) {
    if (names_.use_count() > 1) names_ = std::make_shared<util::InternedNames>(*names_);
    names_->reserve(names_->size() + unknown, 0);
    for (std::size_t k = 0; k < cycle.size(); ++k)
      if (learned[k] == kUnknownTest) learned[k] = names_->intern(cycle[k].test);
    histories_.grow_to(names_->size());
  }
  // A project that reads changes keeps its names' facts up to date from its first cycle with one; one
  // that never sends changes never pays for them.
  if (with_change || name_facts_->size() > 0) extend_name_facts();
  for (std::size_t k = 0; k < cycle.size(); ++k) {
    const MergedResult& r = cycle[k];
    TestHistory& h = histories_.write(learned[k]);
    if (h.known())
      duration_sum_ -= h.median_recent_duration();
    else if (!r.skipped())
      ++known_count_;
    h.observe(r, cycles_seen_);
    if (h.known()) duration_sum_ += h.median_recent_duration();
  }
  if (!changes.keys().empty()) {
    std::vector<std::uint32_t> failing;
    for (std::size_t k = 0; k < cycle.size(); ++k)
      if (cycle[k].real_failure()) failing.push_back(learned[k]);
    if (evidence_.use_count() > 1) evidence_ = std::make_shared<ChangeEvidence>(*evidence_);
    evidence_->learn(changes, failing);
  }
  ++cycles_seen_;
  update_median();
  return report;
}

double Prioritizer::expected_duration(std::string_view test) const { return expected_duration(history(test)); }

double Prioritizer::expected_duration(const TestHistory* h) const noexcept {
  return h != nullptr && h->known() ? h->median_recent_duration() : cold_duration();
}

const TestHistory* Prioritizer::history(std::string_view test) const { return history_at(id_of(test)); }

std::size_t Prioritizer::known_tests() const noexcept { return known_count_; }

std::uint64_t Prioritizer::cycles_seen() const noexcept { return cycles_seen_; }

std::size_t Prioritizer::memory_bytes() const noexcept {
  // The table of names is counted in full by every copy that shares it, as the state table's pages are.
  std::size_t bytes = sizeof(*this) + names_->memory_bytes() + name_facts_->memory_bytes() + histories_.memory_bytes();
  bytes += model_.states.memory_bytes() + evidence_->memory_bytes() + model_.decisions.by_state.capacity() +
           model_.decisions.by_category_pair.capacity() * sizeof(std::uint32_t);
  return bytes;
}
const AgentModel& Prioritizer::model() const noexcept { return model_; }
const AgentConfig& Prioritizer::config() const noexcept { return model_.config; }

double Prioritizer::median_expected_duration() const noexcept { return median_duration_; }

void Prioritizer::update_median() {
  std::vector<double> d;
  d.reserve(known_count_);
  histories_.for_each([&](const TestHistory& h) {
    if (h.known()) d.push_back(h.median_recent_duration());
  });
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
  histories_.for_each([&](const TestHistory& h) {
    if (!h.known()) return;
    ++known_count_;
    duration_sum_ += h.median_recent_duration();
  });
  update_median();
}

void Prioritizer::extend_name_facts() {
  if (name_facts_->size() == names_->size()) return;
  if (name_facts_.use_count() > 1) name_facts_ = std::make_shared<NameFacts>(*name_facts_);
  name_facts_->reserve(names_->size());
  for (std::size_t id = name_facts_->size(); id < names_->size(); ++id)
    name_facts_->append(names_->name(static_cast<TestId>(id)));
}

Prioritizer Prioritizer::restore(AgentModel model, std::vector<std::pair<std::string, TestHistory>> histories,
                                 std::uint64_t cycles_seen, ChangeEvidence evidence) {
  model.config.validate();
  if (model.encoding_version != kEncodingVersion)
    throw DecodeError(DecodeError::Kind::wrong_version, "model was trained on another state encoding");
  Prioritizer p(model.config);
  p.model_ = std::move(model);
  std::size_t bytes = 0;
  for (const auto& entry : histories) bytes += entry.first.size();
  p.names_->reserve(histories.size(), bytes);
  for (auto& [name, h] : histories) {
    const TestId id = p.names_->intern(name);
    p.histories_.grow_to(std::size_t{id} + 1);
    p.histories_.write(id) = std::move(h);  // a name given twice: the last history counts
  }
  p.cycles_seen_ = cycles_seen;
  p.evidence_ = std::make_shared<ChangeEvidence>(std::move(evidence));
  if (!p.evidence_->empty()) p.extend_name_facts();  // it has read changes
  p.recount();
  return p;
}

}  // namespace qprio::tcp
