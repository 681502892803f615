// JsonStringState: which bytes of JSON text belong to a string, for the scans that read only the
// structure around strings (the depth check, the bracket diagnosis). Fed one byte at a time; a plain
// value, one per scan.
#pragma once

namespace qprio::server {

class JsonStringState {
 public:
  // Feeds the next byte: true when it belongs to a string, its quotes included.
  bool inside(char c) noexcept {
    if (in_string_) {
      if (escaped_) {
        escaped_ = false;
      } else if (c == '\\') {
        escaped_ = true;
      } else if (c == '"') {
        in_string_ = false;
      }
      return true;
    }
    in_string_ = c == '"';
    return in_string_;
  }

 private:
  bool in_string_ = false;
  bool escaped_ = false;
};

}  // namespace qprio::server
