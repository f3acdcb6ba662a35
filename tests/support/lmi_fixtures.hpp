#pragma once
// Shared LMI data of the tests and benchmarks (header-only).
#include <cstddef>

#include "helisynth/problem.hpp"

namespace helisynth::test {

/// Makes eps_first .. eps_(last-1) decision variables in [min, max] (every eps by default).
inline void free_epsilons(LmiParams& p, double min = 0.01, double max = 1000.0, std::size_t first = 0,
                          std::size_t last = static_cast<std::size_t>(-1)) {
  for (std::size_t i = first; i < p.epsilon.size() && i < last; ++i) {
    p.epsilon[i].free = true;
    p.epsilon[i].min = min;
    p.epsilon[i].max = max;
  }
}

/// The paper's data with M1 = M2 = 0.01 and every eps free in [0.01, 1000], n channels: a
/// comfortably feasible instance of LMI (31).
inline LmiParams feasible_params(int n) {
  LmiParams p;
  p.M1 = p.M2 = 0.01;
  p.channels = n;
  free_epsilons(p);
  return p;
}

}  // namespace helisynth::test
