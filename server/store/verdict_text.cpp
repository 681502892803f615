#include "server/store/verdict_text.h"

#include <string>

#include "server/store/store_error.h"

namespace qprio::store {

std::string_view verdict_column(tcp::Verdict verdict) noexcept {
  switch (verdict) {
    case tcp::Verdict::passed: return "passed";
    case tcp::Verdict::failed: return "failed";
    case tcp::Verdict::error: return "error";
    case tcp::Verdict::skipped: return "skipped";
  }
  return "passed";
}

tcp::Verdict verdict_from_column(std::string_view text) {
  if (text == "passed") return tcp::Verdict::passed;
  if (text == "failed") return tcp::Verdict::failed;
  if (text == "error") return tcp::Verdict::error;
  if (text == "skipped") return tcp::Verdict::skipped;
  throw StoreError(StoreErrorKind::corrupt, "unknown verdict '" + std::string(text) + "' in the database");
}

std::string_view to_string(EvaluationSource source) noexcept {
  return source == EvaluationSource::served ? "served" : "model";
}

EvaluationSource source_from_column(std::string_view text) {
  if (text == "served") return EvaluationSource::served;
  if (text == "model") return EvaluationSource::model;
  throw StoreError(StoreErrorKind::corrupt, "unknown evaluation source '" + std::string(text) + "' in the database");
}

}  // namespace qprio::store
