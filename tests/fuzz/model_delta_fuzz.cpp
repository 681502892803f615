// Fuzzes AgentModel::apply_delta, the decoder of the model deltas read back from the store's cycle rows
// (a damaged or foreign database file). Contract: a delta applies or throws DecodeError and leaves the
// model as it was; an applied model encodes, and that blob decodes to the same model; the applied
// model's delta against the model it was applied to applies to that model again to the same result.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/tcp/agent_model.h"
#include "tests/fuzz/fuzz_check.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const tcp::AgentModel base = tcp::AgentModel::fresh(tcp::AgentConfig{});
  // What "unchanged" is checked against: the blob (settings, counters, change cells, every reached state).
  // Encoding reads only a model's written pages, where comparing two models reads all 240,000 states, and
  // most inputs are refused: the cheaper check keeps the target fast enough to explore.
  static const std::vector<std::uint8_t> base_bytes = base.to_bytes();
  tcp::AgentModel model = base;
  try {
    model.apply_delta(std::span<const std::uint8_t>(data, size));
  } catch (const tcp::DecodeError&) {
    FUZZ_CHECK(model.to_bytes() == base_bytes);
    return 0;
  }
  FUZZ_CHECK(tcp::AgentModel::from_bytes(model.to_bytes()) == model);
  const auto again = model.delta_bytes(base);
  FUZZ_CHECK(again.has_value());
  tcp::AgentModel replayed = base;
  replayed.apply_delta(*again);
  FUZZ_CHECK(replayed == model);
  return 0;
}
