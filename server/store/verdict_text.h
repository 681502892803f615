// Reading verdicts and evaluation sources back from the database's TEXT columns: the spellings are
// core's (tcp::kVerdictNames) and records.h's; here a spelling the schema's CHECK would have refused
// becomes a typed corrupt-database error. Pure functions; safe from any thread.
#pragma once

#include <optional>
#include <string_view>

#include "core/tcp/result.h"
#include "server/store/records.h"

namespace qprio::store {

inline std::string_view verdict_column(tcp::Verdict verdict) noexcept { return tcp::to_string(verdict); }
// Throws StoreError(corrupt) for a spelling the schema's CHECK would have refused.
tcp::Verdict verdict_from_column(std::string_view text);
EvaluationSource source_from_column(std::string_view text);

}  // namespace qprio::store
