#include "server/http/json_reader.h"

#include <cstring>
#include <new>
#include <optional>

#include "server/http/api_error.h"
#include "server/http/body_buffer.h"
#include "server/http/json_syntax.h"

namespace qprio::server {

namespace {

constexpr std::string_view kByteOrderMark = "\xEF\xBB\xBF";
static_assert(BodyBuffer::kPadding >= simdjson::SIMDJSON_PADDING, "request bodies are read in place");
// A thread keeps its parser (and its buffer for bodies read as a copy) for bodies up to this size (the
// large-request lane's threads see the 100,000-test bodies, about 9 MB, again and again); a larger
// body's are freed after it.
constexpr std::size_t kRetainedBodyBytes = 16u << 20;

}  // namespace

// A thread's parser and padded copy of the body, reused by its next body.
struct JsonReader::Buffers {
  ondemand::parser parser;
  std::unique_ptr<char[]> padded;
  std::size_t capacity = 0;
  bool in_use = false;
};

JsonReader::JsonReader(std::string_view body, std::size_t padding) {
  static thread_local Buffers buffers;
  if (buffers.in_use) {
    own_ = std::make_unique<Buffers>();
    buffers_ = own_.get();
  } else {
    buffers_ = &buffers;
  }
  if (body.starts_with(kByteOrderMark)) {
    skipped_ = kByteOrderMark.size();
    body.remove_prefix(skipped_);
  }
  size_ = body.size();
  if (size_ > simdjson::SIMDJSON_MAXSIZE_BYTES) {
    throw ApiError(413, std::string(error_code::payload_too_large),
                   "a request body of " + std::to_string(size_) + " bytes is larger than the JSON reader takes (" +
                       std::to_string(simdjson::SIMDJSON_MAXSIZE_BYTES) + " bytes)");
  }
  Buffers& b = *buffers_;
  std::size_t readable = size_ + padding;
  if (padding >= simdjson::SIMDJSON_PADDING) {
    text_ = body.data();
  } else {
    if (b.capacity < size_ + simdjson::SIMDJSON_PADDING) {
      b.padded.reset();  // the old copy is not needed: free it before the larger one is taken
      b.capacity = size_ + simdjson::SIMDJSON_PADDING;
      b.padded = std::make_unique_for_overwrite<char[]>(b.capacity);
    }
    std::memcpy(b.padded.get(), body.data(), size_);
    std::memset(b.padded.get() + size_, 0, simdjson::SIMDJSON_PADDING);
    text_ = b.padded.get();
    readable = b.capacity;
  }
  const simdjson::error_code indexed =
      b.parser.iterate(simdjson::padded_string_view(text_, size_, readable)).get(document_);
  if (indexed != simdjson::SUCCESS) fail_index(indexed);  // the buffers are not marked in use yet
  b.in_use = true;
}

JsonReader::~JsonReader() {
  Buffers& b = *buffers_;
  b.in_use = false;
  if (b.capacity > kRetainedBodyBytes + simdjson::SIMDJSON_PADDING) {
    b.padded.reset();
    b.capacity = 0;
  }
  if (b.parser.capacity() > kRetainedBodyBytes) b.parser = ondemand::parser();
}

std::size_t JsonReader::position() noexcept {
  const char* at = nullptr;
  if (document_.current_location().get(at) != simdjson::SUCCESS) return size_;
  return static_cast<std::size_t>(at - text_);
}

void JsonReader::fail_value(std::size_t position) const {
  fail_at(position, value_fault(std::string_view(text_, size_), position));
}

void JsonReader::fail_at(std::size_t position, const std::string& reason) const {
  // 1-based, counting the byte-order mark: the byte a client seeks to in what it sent.
  throw ApiError(400, std::string(error_code::invalid_json),
                 "malformed JSON at byte " + std::to_string(position + skipped_ + 1) + ": " + reason);
}

void JsonReader::fail_index(simdjson::error_code error) const {
  const std::string_view text(text_, size_);
  switch (error) {
    case simdjson::UTF8_ERROR: {
      const SyntaxFault fault = invalid_utf8_fault(text);
      fail_at(fault.offset, fault.reason);
    }
    case simdjson::UNESCAPED_CHARS:
    case simdjson::UNCLOSED_STRING:
      if (const auto fault = string_fault(text)) fail_at(fault->offset, fault->reason);
      break;
    case simdjson::EMPTY:
      fail_at(size_, "unexpected end of input; expected a JSON value");
    case simdjson::MEMALLOC:
      throw std::bad_alloc();
    default:
      break;
  }
  fail_at(0, simdjson::error_message(error));
}

void JsonReader::fail(simdjson::error_code error) {
  if (error == simdjson::MEMALLOC) throw std::bad_alloc();
  if (error == simdjson::INCOMPLETE_ARRAY_OR_OBJECT) {
    // simdjson says only that the brackets do not pair up: find where.
    const SyntaxFault fault = bracket_fault(std::string_view(text_, size_));
    fail_at(fault.offset, fault.reason);
  }
  const std::size_t at = position();
  if (error == simdjson::TRAILING_CONTENT) fail_at(at, "unexpected trailing content");
  if (error == simdjson::TAPE_ERROR) {
    // The structure is wrong here (a missing comma, colon or key): the byte itself is the news.
    if (at >= size_) fail_at(at, "unexpected end of input");
    const auto c = static_cast<unsigned char>(text_[at]);
    if (c >= 0x20 && c < 0x7f) fail_at(at, std::string("unexpected '").append(1, static_cast<char>(c)).append("'"));
  }
  fail_value(at);
}

std::string_view JsonReader::rest() noexcept {
  const std::size_t at = position();
  return std::string_view(text_ + at, size_ - at);
}

ondemand::object JsonReader::root() {
  ondemand::json_type type;
  check(document_.type().get(type));
  if (type != ondemand::json_type::object) {
    check_root_value(type);
    throw bad_request("the request body must be a JSON object");
  }
  ondemand::object object;
  check(document_.get_object().get(object));
  return object;
}

void JsonReader::check_root_value(ondemand::json_type type) {
  const std::size_t at = position();
  const std::string_view text(text_, size_);
  switch (type) {
    case ondemand::json_type::array: {
      ondemand::array array;
      check(document_.get_array().get(array));
      elements(array, [&](ondemand::value& element) { skip(element, 2); });
      finish();
      return;
    }
    case ondemand::json_type::string: {
      std::string_view string;
      const simdjson::error_code error = document_.get_string().get(string);
      if (error == simdjson::TRAILING_CONTENT) fail(error);
      if (error != simdjson::SUCCESS) fail_value(at);
      finish();
      return;
    }
    case ondemand::json_type::object:
      return;
    default:
      break;
  }
  // A top-level number or literal is read as a whole token: simdjson 3.0.1 takes "false3" for false and
  // "4-" (or a 4 followed by control bytes) for 4 there. What follows it is named where it starts ("1 2":
  // byte 3).
  const std::size_t end = scalar_token_end(text, at);
  const std::string_view token = text.substr(at, end - at);
  if (type == ondemand::json_type::number) {
    double number = 0.0;  // simdjson still says whether the number fits a double ("1e999")
    const simdjson::error_code error = document_.get_double().get(number);
    if ((error != simdjson::SUCCESS && error != simdjson::TRAILING_CONTENT) || !is_json_number(token)) fail_value(at);
  } else if (token != "true" && token != "false" && token != "null") {
    fail_value(at);
  }
  std::size_t next = end;
  while (next < size_ && json_space(text_[next])) ++next;
  if (next < size_) fail_at(next, "unexpected trailing content");
}

void JsonReader::finish() {
  const char* at = nullptr;
  if (document_.current_location().get(at) == simdjson::SUCCESS) {
    fail_at(static_cast<std::size_t>(at - text_), "unexpected trailing content");
  }
}

ondemand::json_type JsonReader::kind(ondemand::value& value) {
  ondemand::json_type type;
  check(value.type().get(type));
  return type;
}

ondemand::object JsonReader::object(ondemand::value& value, std::size_t depth) {
  if (depth > kMaxJsonDepth) fail_at(position(), depth_reason());
  ondemand::object object;
  check(value.get_object().get(object));
  return object;
}

ondemand::array JsonReader::array(ondemand::value& value, std::size_t depth) {
  if (depth > kMaxJsonDepth) fail_at(position(), depth_reason());
  ondemand::array array;
  check(value.get_array().get(array));
  return array;
}

// A string without an escape is its bytes in the body as they are (simdjson's index has checked them:
// well-formed UTF-8, no raw control byte), with no copy into the parser's buffer; that is nearly every
// test name. The value is still consumed: the iteration checks what follows it only then.
std::string_view JsonReader::key(ondemand::field& field) {
  const char* start = field.key().raw();
  const auto left = static_cast<std::size_t>(text_ + size_ - start);
  const auto* end = static_cast<const char*>(std::memchr(start, '"', left));
  if (end != nullptr && std::memchr(start, '\\', static_cast<std::size_t>(end - start)) == nullptr) {
    return std::string_view(start, static_cast<std::size_t>(end - start));
  }
  std::string_view name;
  check(field.unescaped_key().get(name));
  return name;
}

// A scalar's reader fails at the scalar's first byte: simdjson may have moved past it by then.
std::string_view JsonReader::string(ondemand::value& value) {
  const std::string_view token = value.raw_json_token();  // the string's text and the blanks after it
  const std::size_t close = token.find_last_of('"');
  if (close != std::string_view::npos && close > 0 && std::memchr(token.data() + 1, '\\', close - 1) == nullptr) {
    ondemand::raw_json_string raw;
    check(value.get_raw_json_string().get(raw));
    return token.substr(1, close - 1);
  }
  const std::size_t at = position();
  std::string_view text;
  if (value.get_string().get(text) != simdjson::SUCCESS) fail_value(at);
  return text;
}

double JsonReader::number(ondemand::value& value) {
  const std::size_t at = position();
  double number = 0.0;
  if (value.get_double().get(number) != simdjson::SUCCESS) fail_value(at);
  return number;
}

bool JsonReader::boolean(ondemand::value& value) {
  const std::size_t at = position();
  bool flag = false;
  if (value.get_bool().get(flag) != simdjson::SUCCESS) fail_value(at);
  return flag;
}

bool JsonReader::null(ondemand::value& value) {
  if (kind(value) != ondemand::json_type::null) return false;
  const std::size_t at = position();
  bool is_null = false;
  if (value.is_null().get(is_null) != simdjson::SUCCESS || !is_null) {
    fail_value(at);
  }
  return true;
}

void JsonReader::skip(ondemand::value& value, std::size_t depth) {
  switch (kind(value)) {
    case ondemand::json_type::object: {
      ondemand::object members_of = object(value, depth);
      members(members_of, [&](std::string_view, ondemand::value& member) { skip(member, depth + 1); });
      break;
    }
    case ondemand::json_type::array: {
      ondemand::array elements_of = array(value, depth);
      elements(elements_of, [&](ondemand::value& element) { skip(element, depth + 1); });
      break;
    }
    case ondemand::json_type::string:
      string(value);
      break;
    case ondemand::json_type::number:
      number(value);
      break;
    case ondemand::json_type::boolean:
      boolean(value);
      break;
    case ondemand::json_type::null:
      null(value);
      break;
  }
}

std::string JsonReader::skip_shown(ondemand::value& value, std::size_t depth) {
  const ondemand::json_type type = kind(value);
  std::string_view shown;
  if (type == ondemand::json_type::object || type == ondemand::json_type::array) {
    const std::size_t start = position();
    skip(value, depth);
    shown = std::string_view(text_ + start, position() - start);
  } else {
    shown = value.raw_json_token();  // a scalar's text and the blanks after it
    skip(value, depth);
  }
  while (!shown.empty() && json_space(shown.back())) shown.remove_suffix(1);
  return std::string(shown);
}

}  // namespace qprio::server
