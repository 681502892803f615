// JsonReader: one request body read with simdjson On-Demand, forward only, straight into typed values
// (no tree). It owns what a body's reader needs beyond the schema: the body read in place when zero
// padding follows it (simdjson reads up to 64 bytes past the end; BodyBuffer keeps that much), else
// copied into this thread's padded buffer; a UTF-8 byte-order mark skipped; the nesting-depth limit;
// every syntax error as ApiError 400 invalid_json "malformed JSON at byte N: ..." (N 1-based; invalid
// UTF-8 also names the member holding it when it can); and a full check of every value the schema does
// not read, so a body is accepted only when all of it is JSON text.
// Not thread-safe: one reader per body, on one thread. The parser (and the copy buffer) it uses belong
// to that thread and are reused by its next body, so a large body's parser memory is not faulted in
// again each time (kept for bodies up to 16 MiB: at most the structural index, 4 bytes per byte).
#pragma once

#include <simdjson.h>

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "server/http/json_depth.h"

namespace qprio::server {

namespace ondemand = simdjson::ondemand;

class JsonReader {
 public:
  // Indexes `body` (simdjson's first stage: structure and UTF-8), in place when `padding` zero bytes
  // readable after its end are enough for simdjson. Throws ApiError invalid_json when it is not JSON
  // text at all (invalid UTF-8, a raw control byte or an unterminated string, nothing but whitespace),
  // 413 payload_too_large beyond what simdjson can index (4 GiB).
  explicit JsonReader(std::string_view body, std::size_t padding = 0);
  ~JsonReader();
  JsonReader(const JsonReader&) = delete;
  JsonReader& operator=(const JsonReader&) = delete;

  // The body's top-level object (depth 1). Valid JSON of another kind throws ApiError invalid_request
  // "the request body must be a JSON object"; anything else invalid_json.
  ondemand::object root();
  // After the top-level object was read: throws invalid_json when anything but whitespace follows it.
  void finish();

  // Calls f(key, value) for each member, in the order written; `value` must be consumed by f (read or
  // skipped). A repeated key is passed again: the caller's last assignment wins, as in a JSON object.
  template <class F>
  void members(ondemand::object& object, F&& f) {
    for (auto member : object) {
      ondemand::field field;
      check(std::move(member).get(field));
      const std::string_view name = key(field);
      f(name, field.value());
    }
  }
  // Calls f(value) for each element; `value` must be consumed by f.
  template <class F>
  void elements(ondemand::array& array, F&& f) {
    for (auto element : array) {
      ondemand::value value;
      check(element.get(value));
      f(value);
    }
  }

  // The value's kind, from its first byte (the value itself is checked when it is read).
  ondemand::json_type kind(ondemand::value& value);
  // Readers of a value of that kind (`depth` is the depth the container would have).
  ondemand::object object(ondemand::value& value, std::size_t depth);
  ondemand::array array(ondemand::value& value, std::size_t depth);
  // Valid until the reader is destroyed (it points into the body, or into the parser's buffer when the
  // string has escapes to decode).
  std::string_view string(ondemand::value& value);
  double number(ondemand::value& value);
  bool boolean(ondemand::value& value);
  // Consumes a null; false (nothing consumed) for any other value.
  bool null(ondemand::value& value);
  // The text from the current position to the end (to bound the size of a list before reading it).
  std::string_view rest() noexcept;
  // Consumes a value of any kind, checked as JSON all the way down.
  void skip(ondemand::value& value, std::size_t depth);
  // skip(), returning the value's text as written (for messages such as "got 2.5").
  std::string skip_shown(ondemand::value& value, std::size_t depth);

  // Throws ApiError invalid_json for `error` (a simdjson failure) at the current position.
  void check(simdjson::error_code error) {
    if (error != simdjson::SUCCESS) fail(error);
  }
  [[noreturn]] void fail(simdjson::error_code error);

 private:
  struct Buffers;
  // A member's name, as string() reads a string.
  std::string_view key(ondemand::field& field);
  // Where the document's iterator stands (the next token), as an offset into the padded copy; size_ at
  // the end.
  std::size_t position() noexcept;
  [[noreturn]] void fail_at(std::size_t position, const std::string& reason) const;
  // fail_at with what is wrong with the value at `position` (value_fault of the body).
  [[noreturn]] void fail_value(std::size_t position) const;
  [[noreturn]] void fail_index(simdjson::error_code error) const;
  void check_root_value(ondemand::json_type type);

  std::unique_ptr<Buffers> own_;  // a reader opened while another is alive on this thread has its own
  Buffers* buffers_ = nullptr;
  const char* text_ = nullptr;  // the body, in place or the padded copy
  std::size_t size_ = 0;        // bytes after the byte-order mark
  std::size_t skipped_ = 0;     // bytes of the byte-order mark (0 or 3)
  ondemand::document document_;
};

}  // namespace qprio::server
