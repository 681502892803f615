// Percentile: the one order-statistic rule of qprio (replay timings, benchmark latencies).
// Pure function over its argument; thread-safe.
#pragma once

#include <vector>

namespace qprio::util {

// The q-quantile (0 <= q <= 1) by linear interpolation between closest ranks (the common "type 7"
// rule: q = 0.5 is the usual median). 0 for an empty sample. Takes the sample by value to sort it.
double percentile(std::vector<double> sample, double q);

}  // namespace qprio::util
