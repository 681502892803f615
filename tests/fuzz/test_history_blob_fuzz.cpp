// Fuzzes TestHistory::from_bytes, the decoder of the per-test feature blob read back from the store (a
// damaged or foreign database file). Contract: a blob decodes or throws DecodeError; a decoded history
// encodes again, and that encoding decodes to the same bytes.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/tcp/byte_codec.h"
#include "core/tcp/test_history.h"
#include "tests/fuzz/fuzz_check.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tcp::TestHistory history;
  try {
    history = tcp::TestHistory::from_bytes(std::span<const std::uint8_t>(data, size));
  } catch (const tcp::DecodeError&) {
    return 0;
  }
  const std::vector<std::uint8_t> bytes = history.to_bytes();
  const std::vector<std::uint8_t> again = tcp::TestHistory::from_bytes(bytes).to_bytes();
  FUZZ_CHECK(again == bytes);
  return 0;
}
