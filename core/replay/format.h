// Format: which kind of CI-history file a replay reads, and how `auto` recognises it from the header.
// Pure functions over their arguments; thread-safe.
#pragma once

#include <optional>
#include <string_view>

namespace qprio::replay {

enum class Format {
  automatic,  // decided from the header line
  tp_rl,      // enriched Apache Commons files of moji1/tp_rl (comma, test_class_name, cycle_id, ...)
  retecs,     // RETECS / IOFROL: Id;Name;Duration;CalcPrio;LastRun;LastResults;Verdict;Cycle (or comma variant)
  csv,        // qprio's own: cycle,test,verdict,duration[,feature...]
  jsonl,      // JSON Lines, one `POST .../cycles` body per line with its changed_files (../shared/data/changes)
};

// "auto", "tp_rl", "retecs", "csv", "jsonl".
std::string_view to_string(Format f) noexcept;
std::optional<Format> parse_format(std::string_view text) noexcept;

// The concrete format a header line announces (never `automatic`); empty when none matches.
std::optional<Format> detect_format(std::string_view header_line);

}  // namespace qprio::replay
