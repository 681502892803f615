// Fuzzes AgentModel::from_bytes, the decoder of the model blob read back from the store (a damaged or
// foreign database file). Contract: a blob decodes or throws DecodeError; a decoded model encodes
// again, and that encoding decodes to the same bytes (no state the codec cannot carry).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/tcp/agent_model.h"
#include "tests/fuzz/fuzz_check.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tcp::AgentModel model;
  try {
    model = tcp::AgentModel::from_bytes(std::span<const std::uint8_t>(data, size));
  } catch (const tcp::DecodeError&) {
    return 0;
  }
  const std::vector<std::uint8_t> bytes = model.to_bytes();
  const std::vector<std::uint8_t> again = tcp::AgentModel::from_bytes(bytes).to_bytes();
  FUZZ_CHECK(again == bytes);
  return 0;
}
