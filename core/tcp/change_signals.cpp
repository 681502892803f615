#include "core/tcp/change_signals.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "core/tcp/test_file.h"

namespace qprio::tcp {

namespace {

// The tokens of a test's id and file, each once.
std::vector<std::string> subject_tokens(const ChangeSubject& s) {
  std::vector<std::string> tokens = name_tokens(s.test);
  if (!s.file.empty())
    for (std::string& t : name_tokens(s.file)) tokens.push_back(std::move(t));
  std::sort(tokens.begin(), tokens.end());
  tokens.erase(std::unique(tokens.begin(), tokens.end()), tokens.end());
  return tokens;
}

void fill_names(const ChangeSet& changes, std::span<const ChangeSubject> subjects, std::vector<ChangeSignal>& out) {
  if (changes.tokens().empty() || subjects.size() < 2) return;
  std::vector<std::vector<std::string>> tokens(subjects.size());
  std::unordered_map<std::string_view, std::uint32_t> df;
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    tokens[i] = subject_tokens(subjects[i]);
    for (const std::string& t : tokens[i]) ++df[t];
  }
  const double n = static_cast<double>(subjects.size());
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    double total = 0.0, shared = 0.0;
    for (const std::string& t : tokens[i]) {
      // A token every test has weighs nothing; one only this test has weighs log(n).
      const double idf = std::log(n / df[t]);
      total += idf;
      if (changes.has_token(t)) shared += idf;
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
