#include "core/tcp/change_signals.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/tcp/test_file.h"

namespace qprio::tcp {

namespace {

void fill_names(const ChangeSet& changes, std::span<const ChangeSubject> subjects, std::vector<ChangeSignal>& out) {
  if (!changes.has_tokens() || subjects.size() < 2) return;
  // Each subject's distinct token hashes, one flat array: subject i owns [begin[i], begin[i + 1]).
  std::vector<std::uint64_t> tokens;
  std::vector<std::size_t> begin(subjects.size() + 1, 0);
  tokens.reserve(subjects.size() * 8);
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    const std::size_t from = tokens.size();
    name_token_hashes(subjects[i].test, tokens);
    if (!subjects[i].file.empty()) name_token_hashes(subjects[i].file, tokens);
    std::sort(tokens.begin() + static_cast<std::ptrdiff_t>(from), tokens.end());
    tokens.erase(std::unique(tokens.begin() + static_cast<std::ptrdiff_t>(from), tokens.end()), tokens.end());
    begin[i + 1] = tokens.size();
  }
  // Document frequencies: the distinct hashes sorted, counted in one pass.
  std::vector<std::uint64_t> sorted(tokens);
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint64_t> distinct;
  std::vector<std::uint32_t> df;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    if (k == 0 || sorted[k] != sorted[k - 1]) {
      distinct.push_back(sorted[k]);
      df.push_back(0);
    }
    ++df.back();
  }
  // A token every test has weighs nothing; one only this test has weighs log(n). Once per distinct
  // token, with whether the change mentions it.
  const double n = static_cast<double>(subjects.size());
  std::vector<double> idf(distinct.size());
  std::vector<bool> mentioned(distinct.size());
  for (std::size_t d = 0; d < distinct.size(); ++d) {
    idf[d] = std::log(n / df[d]);
    mentioned[d] = changes.has_token_hash(distinct[d]);
  }
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    double total = 0.0, shared = 0.0;
    for (std::size_t k = begin[i]; k < begin[i + 1]; ++k) {
      const auto at = static_cast<std::size_t>(std::lower_bound(distinct.begin(), distinct.end(), tokens[k]) - distinct.begin());
      total += idf[at];
      if (mentioned[at]) shared += idf[at];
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
    out[i].own = own_file_changed(subjects[i].test, subjects[i].file, changes);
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
