// Lists of names in the store: the changed files of a cycle or a served order (schema 8 / PostgreSQL 3),
// and a served order's tests, each as one JSON array of strings in a TEXT column, the same text on both
// backends, so `qpriod copy` moves it unchanged. A list is read back only whole (GET cycle, the next POST
// of a served cycle), never queried by element. Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::store {

// The column's text: empty (a NULL column) for an empty list. Throws StoreError (invalid_argument) for
// a name nlohmann cannot write (not UTF-8).
std::optional<std::string> file_list_column(std::span<const std::string> files, std::string_view what);
// The list from the column's text (empty: NULL, an empty list). Throws StoreError (corrupt) when the
// text is not a JSON array of strings; `what` names it in the message.
std::vector<std::string> file_list_from_column(std::optional<std::string_view> text, std::string_view what);

// A served order's column: its tests in order ("[]" for none). Throws StoreError (invalid_argument) for
// a name that cannot be written, naming the cycle id.
std::string served_order_column(std::span<const std::string> order, std::string_view client_id);
// The tests back. Throws StoreError (corrupt) when the text is not a JSON array of names.
std::vector<std::string> served_order_from_column(std::string_view text, std::string_view project,
                                                  std::string_view client_id);

// The same for a cycle's change failures (test ids): "[3,17]"; written only for a cycle with changed
// files, so `with_changes` false gives a NULL column.
std::optional<std::string> id_list_column(std::span<const std::uint32_t> ids, bool with_changes);
std::vector<std::uint32_t> id_list_from_column(std::optional<std::string_view> text, std::string_view what);

}  // namespace qprio::store
