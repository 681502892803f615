#include "tests/support/paths.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace qprio::testing {

namespace {
std::filesystem::path must_exist(const std::filesystem::path& p, const char* what) {
  if (!std::filesystem::exists(p)) {
    std::string msg = std::string(what) + " is missing: " + p.string();
    ADD_FAILURE() << msg;
    throw std::runtime_error(msg);
  }
  return p;
}
}  // namespace

std::filesystem::path shared_dir() {
  return must_exist(std::filesystem::path(QPRIO_SHARED_DIR), "reference data directory (../shared)");
}
std::filesystem::path shared_file(const std::filesystem::path& relative) {
  return must_exist(shared_dir() / relative, "reference file");
}
std::filesystem::path fixtures_dir() { return must_exist(QPRIO_TEST_FIXTURES, "test fixtures directory"); }
std::filesystem::path qpriod_binary() { return must_exist(QPRIOD_BINARY, "qpriod binary"); }
std::filesystem::path qprio_binary() { return must_exist(QPRIO_CLI_BINARY, "qprio binary"); }

}  // namespace qprio::testing
