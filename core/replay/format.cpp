#include "core/replay/format.h"

#include <algorithm>
#include <vector>

#include "core/replay/delimited_text.h"
#include "core/util/enum_names.h"

namespace qprio::replay {

namespace {
constexpr auto kFormatNames = util::make_enum_names<Format>(
    {{Format::automatic, "auto"}, {Format::tp_rl, "tp_rl"}, {Format::retecs, "retecs"}, {Format::csv, "csv"}, {Format::jsonl, "jsonl"}});
}  // namespace

std::string_view to_string(Format f) noexcept { return kFormatNames.name(f); }

std::optional<Format> parse_format(std::string_view text) noexcept { return kFormatNames.parse(text); }

namespace {

bool has_all(const std::vector<std::string_view>& fields, std::initializer_list<std::string_view> names) {
  return std::all_of(names.begin(), names.end(), [&](std::string_view name) {
    return std::find(fields.begin(), fields.end(), name) != fields.end();
  });
}

}  // namespace

std::optional<Format> detect_format(std::string_view header_line) {
  text::LineCursor cursor(header_line);  // strips a BOM and a trailing CR
  std::string_view line;
  if (!cursor.next(line)) return std::nullopt;
  if (const std::string_view t = text::trim(line); !t.empty() && t.front() == '{') return Format::jsonl;

  text::FieldSplitter comma(',');
  if (!comma.split(line)) {
    const auto& f = comma.fields();
    if (f.size() >= 4 && f[0] == "cycle" && f[1] == "test" && f[2] == "verdict" && f[3] == "duration")
      return Format::csv;
    if (has_all(f, {"test_class_name", "cycle_id", "current_failures", "time"})) return Format::tp_rl;
    if (has_all(f, {"Name", "Duration", "Verdict", "Cycle"})) return Format::retecs;
  }
  text::FieldSplitter semicolon(';');
  if (!semicolon.split(line) && has_all(semicolon.fields(), {"Name", "Duration", "Verdict", "Cycle"}))
    return Format::retecs;
  return std::nullopt;
}

}  // namespace qprio::replay
