#pragma once
// The median of a sample by partial sort, as the per-frame tests use it.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace efio {

/// The element at n/2 in sorted order (for an even n, the upper of the two middle ones);
/// reorders `v`, which must not be empty.
inline double upperMedian(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace efio
