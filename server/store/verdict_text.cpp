#include "server/store/verdict_text.h"

#include <string>

#include "server/store/store_error.h"

namespace qprio::store {

tcp::Verdict verdict_from_column(std::string_view text) {
  if (const auto verdict = tcp::parse_verdict(text)) return *verdict;
  throw StoreError(StoreErrorKind::corrupt, "unknown verdict '" + std::string(text) + "' in the database");
}

std::string_view to_string(EvaluationSource source) noexcept { return kEvaluationSourceNames.name(source); }

EvaluationSource source_from_column(std::string_view text) {
  if (const auto source = kEvaluationSourceNames.parse(text)) return *source;
  throw StoreError(StoreErrorKind::corrupt, "unknown evaluation source '" + std::string(text) + "' in the database");
}

}  // namespace qprio::store
