// The stored text of a list of detection shares (cycle_detections.qprio: a JSON array of numbers, as the
// commit wrote it) read back without a json tree: GET .../subsets reads a thousand such lists per answer.
// Pure function; thread-safe.
#pragma once

#include <string_view>
#include <vector>

namespace qprio::store {

// The numbers of `text` ("[0.1,0.25,1.0]"; blanks allowed). Throws StoreError (corrupt) naming `cycle`
// when the text is not an array of finite numbers.
std::vector<double> parse_share_list(std::string_view text, std::string_view cycle);

}  // namespace qprio::store
