// Fuzzes the RETECS / IOFROL (semicolon or comma) replay reader: parse_dataset with the format fixed, so every input
// reaches this reader's header and row checks. Contract: tests/fuzz/dataset_fuzz_check.h.
#include <cstddef>
#include <cstdint>

#include "tests/fuzz/dataset_fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  qprio::fuzz::check_dataset_reader(data, size, qprio::replay::Format::retecs);
  return 0;
}
