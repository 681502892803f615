#include "server/service/cycle_identity.h"

#include <cstdint>
#include <cstdio>
#include <cstring>

#include "core/util/fnv1a.h"
#include "server/service/validation.h"

namespace qprio::server {

namespace {

// Marks of the optional parts: no test name is this long, so a mark cannot read as a length prefix.
constexpr std::uint64_t kFlakyMark = ~std::uint64_t{0};
constexpr std::uint64_t kRevisionMark = kFlakyMark - 1;
constexpr std::uint64_t kFileMark = kFlakyMark - 2;
constexpr std::uint64_t kChangedFilesMark = kFlakyMark - 3;
constexpr std::uint64_t kExecutedOrderMark = kFlakyMark - 4;
static_assert(kMaxTestNameBytes < kExecutedOrderMark);

// Two FNV-1a streams of 64 bits (different bases) over a length-prefixed canonical encoding, fed in one
// loop: the same values as two Fnv1a64 fed one after the other, with the two multiply chains overlapping.
struct Fnv {
  std::uint64_t a, b;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    std::uint64_t x = a, y = b;
    for (std::size_t k = 0; k < n; ++k) {
      x = (x ^ p[k]) * util::Fnv1a64::kPrime;
      y = (y ^ p[k]) * util::Fnv1a64::kPrime;
    }
    a = x;
    b = y;
  }
  void u64(std::uint64_t v) { bytes(&v, sizeof v); }
  void str(const std::string& s) {
    u64(s.size());
    bytes(s.data(), s.size());
  }
  void real(double d) {
    if (d == 0.0) d = 0.0;  // -0 and +0 are the same duration
    std::uint64_t bits;
    std::memcpy(&bits, &d, sizeof bits);
    u64(bits);
  }
  void strings(std::uint64_t mark, std::span<const std::string> list) {
    if (list.empty()) return;
    u64(mark);
    u64(list.size());
    for (const auto& s : list) str(s);
  }
};

}  // namespace

std::string content_hash(const std::string& cycle, const std::vector<tcp::TestResult>& results,
                         const std::optional<std::string>& revision, std::span<const std::string> changed_files,
                         std::span<const std::string> executed_order) {
  // Two independent FNV streams give 128 bits: collisions between honest retries are out of reach.
  Fnv f{util::Fnv1a64::kOffsetBasis, 0x84222325cbf29ce4ULL};
  f.str(cycle);
  f.u64(results.size());
  for (const auto& r : results) {
    f.str(r.test);
    f.u64(static_cast<std::uint64_t>(r.verdict));
    f.real(r.duration);
    f.u64(r.features.size());
    for (const auto& [name, value] : r.features) {
      f.str(name);
      f.real(value);
    }
    if (r.flaky) f.u64(kFlakyMark);
    if (!r.file.empty()) {
      f.u64(kFileMark);
      f.str(r.file);
    }
  }
  // After the counted results nothing else is fed, so a mark cannot be read as part of one.
  if (revision) {
    f.u64(kRevisionMark);
    f.str(*revision);
  }
  f.strings(kChangedFilesMark, changed_files);
  f.strings(kExecutedOrderMark, executed_order);  // its order matters: the order the tests ran
  char out[33];
  std::snprintf(out, sizeof out, "%016llx%016llx", static_cast<unsigned long long>(f.a),
                static_cast<unsigned long long>(f.b));
  return out;
}

std::string cycle_content_hash(const CycleRequest& request) {
  return content_hash(request.cycle, request.results, request.revision, request.changed_files, request.executed_order);
}

}  // namespace qprio::server
