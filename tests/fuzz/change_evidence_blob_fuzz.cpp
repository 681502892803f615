// Fuzzes ChangeEvidence::from_bytes, the decoder of a project's change evidence read back from the store
// (a damaged or foreign database file). Contract: a blob decodes or throws DecodeError; decoded evidence
// encodes again, that encoding decodes to equal evidence, and reading it for a change never fails.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/tcp/byte_codec.h"
#include "core/tcp/change_evidence.h"
#include "tests/fuzz/fuzz_check.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tcp::ChangeEvidence evidence;
  try {
    evidence = tcp::ChangeEvidence::from_bytes(std::span<const std::uint8_t>(data, size));
  } catch (const tcp::DecodeError&) {
    return 0;
  }
  const std::vector<std::uint8_t> bytes = evidence.to_bytes();
  FUZZ_CHECK(tcp::ChangeEvidence::from_bytes(bytes) == evidence);
  const tcp::ChangeSet change({"src/a.c", "src/b/c.c", "x"});
  evidence.for_each_link(change, [](std::uint32_t, tcp::ChangeEvidence::Rate rate, std::string_view) {
    FUZZ_CHECK(rate.failed >= 0.0 && rate.changed >= 0.0 && rate.failures <= rate.changes);
  });
  evidence.learn(change, std::vector<std::uint32_t>{0, 7});
  FUZZ_CHECK(tcp::ChangeEvidence::from_bytes(evidence.to_bytes()) == evidence);
  return 0;
}
