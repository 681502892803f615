#include "core/tcp/test_file.h"

#include <algorithm>
#include <array>
#include <cctype>

#include "core/tcp/change_set.h"
#include "core/util/fnv1a.h"

namespace qprio::tcp {

namespace {

bool ends_with(std::string_view s, std::string_view suffix) noexcept {
  return s.size() > suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}
bool starts_with(std::string_view s, std::string_view prefix) noexcept {
  return s.size() > prefix.size() && s.substr(0, prefix.size()) == prefix;
}
bool is_upper(char c) noexcept { return c >= 'A' && c <= 'Z'; }
bool is_lower(char c) noexcept { return c >= 'a' && c <= 'z'; }
bool is_digit(char c) noexcept { return c >= '0' && c <= '9'; }

// s.find_first_of(set) for a set of two or three bytes, as one pass: the library's loops over the text
// with a memchr of the set per byte, and every test name of a ranking goes through here.
template <std::size_t N>
std::size_t find_any(std::string_view s, const char (&set)[N]) noexcept {
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t k = 0; k + 1 < N; ++k)
      if (s[i] == set[k]) return i;
  return std::string_view::npos;
}

// The affixes test frameworks put around the name of what a test tests.
constexpr std::array<std::string_view, 13> kSuffixes = {"Suite", "Tests", "Test", "Spec",  "IT",    "_test", "_tests",
                                                        "_spec", "-test", "-spec", ".test", ".spec", "_steps"};
constexpr std::array<std::string_view, 3> kPrefixes = {"test_", "test-", "Test"};

// Drops one test affix on each side, lowercases, removes '_' and '-'.
std::string normalize(std::string_view name) {
  std::string_view core = name;
  for (std::string_view s : kSuffixes)
    if (ends_with(core, s)) {
      core.remove_suffix(s.size());
      break;
    }
  for (std::string_view p : kPrefixes)
    // "Test" only before a capital: TestFoo, not Testament.
    if (starts_with(core, p) && (p != "Test" || is_upper(core[p.size()]))) {
      core.remove_prefix(p.size());
      break;
    }
  std::string out;
  out.reserve(core.size());
  for (char c : core) {
    if (c == '_' || c == '-') continue;
    out.push_back(is_upper(c) ? static_cast<char>(c - 'A' + 'a') : c);
  }
  return out;
}

}  // namespace

std::string_view file_of_id(std::string_view test) noexcept {
  const std::size_t colons = test.find("::");
  if (test.find('/') == std::string_view::npos && colons == std::string_view::npos) return {};
  std::string_view file = test.substr(0, colons);
  const std::size_t cut = find_any(file, "# ");
  return cut == std::string_view::npos ? file : file.substr(0, cut);
}

std::string file_stem(std::string_view path) {
  const std::size_t slash = path.rfind('/');
  std::string_view base = slash == std::string_view::npos ? path : path.substr(slash + 1);
  // The extension goes; "foo.test.js" leaves "foo.test", whose affix normalize drops.
  const std::size_t dot = base.rfind('.');
  if (dot != std::string_view::npos && dot > 0) base = base.substr(0, dot);
  return normalize(base);
}

std::string id_stem(std::string_view id) {
  std::string_view name = id.substr(0, find_any(id, "#( "));
  std::size_t dot = name.rfind('.');
  std::string_view last = dot == std::string_view::npos ? name : name.substr(dot + 1);
  // Class.method: a lowercase method after a capitalised class names the class's test.
  if (dot != std::string_view::npos && !last.empty() && is_lower(last[0])) {
    const std::string_view before = name.substr(0, dot);
    const std::size_t prev = before.rfind('.');
    const std::string_view cls = prev == std::string_view::npos ? before : before.substr(prev + 1);
    if (!cls.empty() && is_upper(cls[0])) last = cls;
  }
  return normalize(last);
}

std::string test_stem(std::string_view test, std::string_view file) {
  if (!file.empty()) return file_stem(file);
  const std::string_view from_id = file_of_id(test);
  return from_id.empty() ? id_stem(test) : file_stem(from_id);
}

namespace {
// Feeds each lowercased word of `text` (see name_tokens) to `word`, a sink with push(char) and flush():
// a word ends at flush, which the sink drops when it holds one letter.
template <class Word>
void for_each_word(std::string_view text, Word& word) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (is_upper(c)) {
      // A capital starts a word after a lowercase letter or digit, and ends an acronym before one
      // ("HTTPServer" -> http, server).
      const bool after_lower = i > 0 && (is_lower(text[i - 1]) || is_digit(text[i - 1]));
      const bool acronym_end = i > 0 && is_upper(text[i - 1]) && i + 1 < text.size() && is_lower(text[i + 1]);
      if (after_lower || acronym_end) word.flush();
      word.push(static_cast<char>(c - 'A' + 'a'));
    } else if (is_lower(c) || is_digit(c) || static_cast<unsigned char>(c) >= 0x80) {
      word.push(c);
    } else {
      word.flush();
    }
  }
  word.flush();
}

// The words as strings.
struct WordList {
  std::vector<std::string>& out;
  std::string word;
  void push(char c) { word.push_back(c); }
  void flush() {
    if (word.size() > 1) out.push_back(word);
    word.clear();
  }
};

// The words as their FNV-1a hashes, hashed byte by byte as they are read: the hash of a word's bytes
// without a buffer for the word (a ranking hashes the words of every test name).
struct WordHashes {
  std::vector<std::uint64_t>& out;
  util::Fnv1a64 hash;
  std::size_t size = 0;
  void push(char c) {
    const auto byte = static_cast<std::uint8_t>(c);
    hash.add(std::span<const std::uint8_t>(&byte, 1));
    ++size;
  }
  void flush() {
    if (size > 1) out.push_back(hash.value());
    hash = util::Fnv1a64();
    size = 0;
  }
};
}  // namespace

std::vector<std::string> name_tokens(std::string_view text) {
  std::vector<std::string> tokens;
  WordList words{tokens, {}};
  for_each_word(text, words);
  return tokens;
}

void name_token_hashes(std::string_view text, std::vector<std::uint64_t>& out) {
  WordHashes words{out, util::Fnv1a64(), 0};
  for_each_word(text, words);
}

void distinct_token_hashes(std::string_view text, std::string_view more, std::vector<std::uint64_t>& out) {
  const std::size_t from = out.size();
  name_token_hashes(text, out);
  if (!more.empty()) name_token_hashes(more, out);
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(from), out.end());
  out.erase(std::unique(out.begin() + static_cast<std::ptrdiff_t>(from), out.end()), out.end());
}

bool own_file_changed(std::string_view test, std::string_view file, const NameFacts::Of& facts,
                      const ChangeSet& changes) {
  if (changes.empty()) return false;
  // The file given, then the id's file part, then the stem: the file's, or the id's own when the file is
  // none or the id's file part (then the facts hold it).
  const bool id_file = file.empty() || is_id_file(test, file, facts);
  if (!id_file && changes.contains(file)) return true;
  if (facts.id_file_length > 0 && changes.contains_hash(facts.id_file_hash)) return true;
  if (id_file) return facts.has_stem && changes.has_stem_hash(facts.stem_hash);
  const std::string stem = file_stem(file);
  return !stem.empty() && changes.has_stem(stem);
}

bool own_file_changed(std::string_view test, std::string_view file, const ChangeSet& changes) {
  return !changes.empty() && own_file_changed(test, file, NameFacts::of_name(test), changes);
}

}  // namespace qprio::tcp
