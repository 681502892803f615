// The spelling of verdicts and evaluation sources in the database's TEXT columns.
// Pure functions; safe from any thread.
#pragma once

#include <optional>
#include <string_view>

#include "core/tcp/result.h"
#include "server/store/records.h"

namespace qprio::store {

std::string_view verdict_column(tcp::Verdict verdict) noexcept;
// Throws StoreError(corrupt) for a spelling the schema's CHECK would have refused.
tcp::Verdict verdict_from_column(std::string_view text);
EvaluationSource source_from_column(std::string_view text);

}  // namespace qprio::store
