// A cycle's identity beyond its id: the content hash that tells a retried POST of a recorded cycle (same
// content: answered as before) from a conflicting one (different content: 409). The stored hashes of
// every database compare against it, so its encoding never changes: a new part of the content is fed
// only when given, so cycles without it hash as before it existed.
// Pure functions; thread-safe.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/tcp/result.h"
#include "server/service/requests.h"

namespace qprio::server {

// Hex digest (32 digits) over a canonical encoding of the cycle id and its results (order, names,
// verdicts, durations, features, flaky marks, files). Not cryptographic: it guards against accidental
// reuse of a cycle id. The revision, a result's file, the changed files (canonical_changed_files) and
// the executed order are fed only when given.
std::string content_hash(const std::string& cycle, const std::vector<tcp::TestResult>& results,
                         const std::optional<std::string>& revision = std::nullopt,
                         std::span<const std::string> changed_files = {},
                         std::span<const std::string> executed_order = {});

// content_hash of the request; its changed_files must be canonical (canonical_changed_files).
std::string cycle_content_hash(const CycleRequest& request);

}  // namespace qprio::server
