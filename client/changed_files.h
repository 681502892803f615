// Changed files: the list of repository-relative paths a cycle's change touched, as `--changed-files`
// reads it and as qpriod accepts it in `changed_files`. Pure functions; safe from any thread.
#pragma once

#include <cstddef>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::client {

// qpriod's bounds for `changed_files` (docs/API.md): a list over them would make the whole request a 400.
constexpr std::size_t kMaxChangedFiles = 100000;
constexpr std::size_t kMaxChangedFileBytes = 4096;

// One path per line, as `git diff --name-only` prints them. Blank (or all-blank) lines are ignored and
// a trailing CR is dropped (a list written on Windows); nothing else is trimmed, since a path may
// begin or end with a blank.
std::vector<std::string> read_changed_files(std::istream& in);

// Whether `text` is well-formed UTF-8 (no overlong forms, surrogates or code points past U+10FFFF):
// what qpriod requires of a path. A path git prints in another encoding is not.
bool is_valid_utf8(std::string_view text) noexcept;

// Makes `files` sendable: repeats merged (first place kept), paths over kMaxChangedFileBytes or not
// valid UTF-8 dropped (either would make qpriod refuse the whole request),
// and a list still over kMaxChangedFiles dropped entirely (a change that large, a merge or a vendored
// update, says nothing about any one test). Returns why something was dropped, empty when nothing was.
std::string fit_changed_files(std::vector<std::string>& files);

}  // namespace qprio::client
