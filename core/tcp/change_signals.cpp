#include "core/tcp/change_signals.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "core/tcp/test_file.h"

namespace qprio::tcp {

namespace {

// The distinct token hashes of one ranking with their document frequencies, each hash one probe of an
// open-addressing table (at least twice as many slots as tokens) instead of a sort and a binary search.
class TokenFrequencies {
 public:
  explicit TokenFrequencies(std::size_t tokens) {
    while ((std::size_t{1} << bits_) < 2 * tokens) ++bits_;
    slots_.assign(std::size_t{1} << bits_, kEmpty);
    distinct_.reserve(tokens);
    df_.reserve(tokens);
  }
  // The dense index of `hash`, counted once more.
  std::uint32_t count(std::uint64_t hash) {
    const std::size_t mask = slots_.size() - 1;
    // Fibonacci hashing: the hash's high bits after a multiply spread FNV's similar words over the table.
    for (std::size_t at = (hash * 0x9e3779b97f4a7c15ULL) >> (64 - bits_);; at = (at + 1) & mask) {
      if (slots_[at] == kEmpty) {
        slots_[at] = static_cast<std::uint32_t>(distinct_.size());
        distinct_.push_back(hash);
        df_.push_back(0);
      }
      const std::uint32_t index = slots_[at];
      if (distinct_[index] == hash) {
        ++df_[index];
        return index;
      }
    }
  }
  std::span<const std::uint64_t> distinct() const noexcept { return distinct_; }
  std::span<const std::uint32_t> df() const noexcept { return df_; }

 private:
  static constexpr std::uint32_t kEmpty = 0xffffffffu;
  unsigned bits_ = 4;
  std::vector<std::uint32_t> slots_;
  std::vector<std::uint64_t> distinct_;
  std::vector<std::uint32_t> df_;
};

// What the subject's prioritizer worked out of its name, when it did.
std::optional<NameFacts::Of> facts_of(const ChangeSubject& s) noexcept {
  if (s.facts == nullptr || s.id >= s.facts->size()) return std::nullopt;
  return s.facts->of(s.id);
}

void fill_names(const ChangeSet& changes, std::span<const ChangeSubject> subjects, std::vector<ChangeSignal>& out) {
  if (!changes.has_tokens() || subjects.size() < 2) return;
  // Each subject's distinct token hashes, one flat array: subject i owns [begin[i], begin[i + 1]), sorted,
  // which is the order its weights are summed in.
  std::vector<std::uint64_t> tokens;
  std::vector<std::size_t> begin(subjects.size() + 1, 0);
  tokens.reserve(subjects.size() * 8);
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    const ChangeSubject& subject = subjects[i];
    if (const auto facts = facts_of(subject); facts && (subject.file.empty() || is_id_file(subject.test, subject.file, *facts))) {
      // The id's file part adds no word the id lacks: the name's tokens, sorted and distinct already.
      tokens.insert(tokens.end(), facts->tokens.begin(), facts->tokens.end());
    } else {
      distinct_token_hashes(subject.test, subject.file, tokens);
    }
    begin[i + 1] = tokens.size();
  }
  // Document frequencies, and each token's index among the distinct ones.
  TokenFrequencies frequencies(tokens.size());
  std::vector<std::uint32_t> index(tokens.size());
  for (std::size_t k = 0; k < tokens.size(); ++k) index[k] = frequencies.count(tokens[k]);
  // A token every test has weighs nothing; one only this test has weighs log(n). Once per distinct
  // token, with whether the change mentions it.
  const double n = static_cast<double>(subjects.size());
  const std::span<const std::uint64_t> distinct = frequencies.distinct();
  const std::span<const std::uint32_t> df = frequencies.df();
  // The weight depends on the frequency alone, and most tokens share a few (one test's own words: 1), so
  // each frequency's logarithm is taken once.
  std::vector<double> idf(distinct.size());
  std::vector<std::uint8_t> mentioned(distinct.size());
  std::vector<double> idf_of_df(subjects.size() + 1, -1.0);  // -1: not taken yet (a weight is >= 0)
  for (std::size_t d = 0; d < distinct.size(); ++d) {
    double& weight = idf_of_df[df[d]];
    if (weight < 0.0) weight = std::log(n / df[d]);
    idf[d] = weight;
    mentioned[d] = changes.has_token_hash(distinct[d]) ? 1 : 0;
  }
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    double total = 0.0, shared = 0.0;
    for (std::size_t k = begin[i]; k < begin[i + 1]; ++k) {
      total += idf[index[k]];
      if (mentioned[index[k]]) shared += idf[index[k]];
    }
    out[i].names = total > 0.0 ? shared / total : 0.0;
  }
}

}  // namespace

std::vector<ChangeSignal> change_signals(const ChangeSet& changes, const ChangeEvidence& evidence,
                                         std::span<const ChangeSubject> subjects) {
  std::vector<ChangeSignal> out(subjects.size());
  if (changes.empty()) return out;
  std::uint32_t max_id = 0;
  bool any_known = false;
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    const auto facts = facts_of(subjects[i]);
    out[i].own = facts ? own_file_changed(subjects[i].test, subjects[i].file, *facts, changes)
                       : own_file_changed(subjects[i].test, subjects[i].file, changes);
    if (subjects[i].id != 0xffffffffu) {
      max_id = std::max(max_id, subjects[i].id);
      any_known = true;
    }
  }
  if (any_known && !evidence.empty()) {
    // Where each known id sits among the subjects (a duplicate name: its first entry carries it).
    std::vector<std::uint32_t> slot(std::size_t{max_id} + 1, 0xffffffffu);
    for (std::size_t i = subjects.size(); i-- > 0;)
      if (subjects[i].id != 0xffffffffu) slot[subjects[i].id] = static_cast<std::uint32_t>(i);
    evidence.for_each_link(changes, [&](std::uint32_t test, ChangeEvidence::Rate rate, std::string_view key) {
      if (test > max_id || slot[test] == 0xffffffffu) return;
      ChangeSignal& s = out[slot[test]];
      if (rate.value() > s.co_failure) {
        s.co_failure = rate.value();
        s.co_rate = rate;
        s.co_key = key;
      }
    });
    for (std::size_t i = 0; i < subjects.size(); ++i)
      if (subjects[i].id != 0xffffffffu && slot[subjects[i].id] != i) {
        const ChangeSignal& first = out[slot[subjects[i].id]];
        out[i].co_failure = first.co_failure;
        out[i].co_rate = first.co_rate;
        out[i].co_key = first.co_key;
      }
  }
  fill_names(changes, subjects, out);
  return out;
}

namespace {
template <std::size_t N>
std::uint8_t level_of(double x, const std::array<double, N>& from) noexcept {
  std::uint8_t level = 0;
  while (level < from.size() && x >= from[level]) ++level;
  return level;
}
}  // namespace

std::uint8_t change_level(const ChangeSignal& s) noexcept {
  static constexpr std::array<double, 3> kCoFailureFrom = {0.05, 0.15, 0.4};
  static constexpr std::array<double, 2> kNamesFrom = {0.2, 0.5};
  const std::uint8_t co = level_of(s.co_failure, kCoFailureFrom), names = level_of(s.names, kNamesFrom);
  return static_cast<std::uint8_t>((s.own ? kOwnLevel : 0) | co << 2 | names);
}

}  // namespace qprio::tcp
