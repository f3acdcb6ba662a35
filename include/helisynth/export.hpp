#pragma once
// Export of feasp's program for LMI (31) to other solvers' input formats.
#include <string>

#include "helisynth/lmi.hpp"

namespace helisynth {

struct SdpaOptions {
  // Add feasp's radius constraint |x|_2 <= R as the block [[R, x^T], [x, R I]] >= 0.
  // At the bundled problems' R = 1e9 it is inactive at the optimum and only hurts the
  // other solvers' scaling (CSDP solves the paper's problem with it; SDPA 7.3 with default
  // parameters stops with phase noINFO), so it can be left out.
  bool radius_block = true;
};

/// feasp's program  minimise t  s.t.  t I - F_k(x) >= 0 (relaxed blocks), -F_k(x) >= 0 (hard
/// eps bounds), optionally the radius block, in SDPA sparse format (".dat-s"), which SDPA
/// and CSDP read:  minimise c^T y  s.t.  sum_i y_i G_i - G_0 >= 0  with y = (x, t), so
/// G_i = -F_ki (and I in the relaxed blocks for t), G_0 = F_k0, c = e_t. The 1 x 1 blocks
/// (gamma, eps bounds) form one diagonal block. Entries are the upper triangles, 1-based,
/// written with 17 significant digits.
std::string to_sdpa(const Lmi& lmi, const SdpaOptions& options = {});

}  // namespace helisynth
