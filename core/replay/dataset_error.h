// DatasetError: why a CI-history file could not be read, with the 1-based line it concerns.
// An immutable exception value; thread-safe.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

namespace qprio::replay {

class DatasetError : public std::runtime_error {
 public:
  // line 0 means the problem is not tied to a line (e.g. the file cannot be opened).
  DatasetError(std::size_t line, std::string reason)
      : std::runtime_error(line == 0 ? reason : "line " + std::to_string(line) + ": " + reason),
        line_(line),
        reason_(std::move(reason)) {}

  std::size_t line() const noexcept { return line_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::size_t line_;
  std::string reason_;
};

}  // namespace qprio::replay
