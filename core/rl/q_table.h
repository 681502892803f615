// QTable: a flat, contiguous states x actions array of action values, row-major by state.
// Not thread-safe for writes; concurrent const reads are safe.
#pragma once

#include <cstddef>
#include <vector>

namespace qprio::rl {

class QTable {
 public:
  QTable() = default;
  QTable(std::size_t states, std::size_t actions, double initial = 0.0)
      : states_(states), actions_(actions), values_(states * actions, initial) {}

  std::size_t states() const noexcept { return states_; }
  std::size_t actions() const noexcept { return actions_; }

  double& at(std::size_t s, std::size_t a) noexcept { return values_[s * actions_ + a]; }
  double at(std::size_t s, std::size_t a) const noexcept { return values_[s * actions_ + a]; }
  const double* row(std::size_t s) const noexcept { return values_.data() + s * actions_; }
  double* row(std::size_t s) noexcept { return values_.data() + s * actions_; }

  // Greedy action; ties go to the lowest index, as numpy's argmax.
  std::size_t greedy(std::size_t s) const noexcept {
    const double* r = row(s);
    std::size_t best = 0;
    for (std::size_t a = 1; a < actions_; ++a)
      if (r[a] > r[best]) best = a;
    return best;
  }
  double max_value(std::size_t s) const noexcept { return row(s)[greedy(s)]; }

  const std::vector<double>& values() const noexcept { return values_; }
  std::vector<double>& values() noexcept { return values_; }

  friend bool operator==(const QTable&, const QTable&) = default;

 private:
  std::size_t states_ = 0;
  std::size_t actions_ = 0;
  std::vector<double> values_;
};

}  // namespace qprio::rl
