// SDPA sparse format of feasp's program (export.hpp).
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "helisynth/export.hpp"

namespace helisynth {
namespace {

// One SDPA block: one of the LMI's matrix blocks, or the diagonal block gathering the 1 x 1
// ones (`members`: LMI block indices, one diagonal position each).
struct SdpaBlock {
  int lmi_block = -1;
  std::vector<int> members;
};

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::string to_sdpa(const Lmi& lmi, const SdpaOptions& options) {
  const int nx = lmi.variables.count;
  const int t_index = nx + 1;  // SDPA numbers variables from 1
  std::vector<SdpaBlock> blocks;
  SdpaBlock diagonal;
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    if (lmi.blocks[k].size == 1) {
      diagonal.members.push_back(static_cast<int>(k));
    } else {
      SdpaBlock b;
      b.lmi_block = static_cast<int>(k);
      blocks.push_back(b);
    }
  }
  std::ostringstream out;
  out << "\"helisynth: feasp program of LMI (31), n = " << lmi.variables.n << ", variables (x, t), x as in "
      << "the certificate's variables, t last\"\n";
  const int nblocks = static_cast<int>(blocks.size()) + (diagonal.members.empty() ? 0 : 1) + (options.radius_block ? 1 : 0);
  // Bare numbers on the size lines, the form every SDPA-format reader accepts.
  out << nx + 1 << "\n" << nblocks << "\n";
  for (const auto& b : blocks) out << lmi.blocks[static_cast<std::size_t>(b.lmi_block)].size << " ";
  if (!diagonal.members.empty()) out << -static_cast<int>(diagonal.members.size()) << " ";
  if (options.radius_block) out << nx + 1 << " ";
  out << "\n";
  for (int i = 0; i < nx; ++i) out << "0 ";
  out << "1\n";

  // Matrix 0 is G_0 = F_k0; matrix i is G_i = -F_ki (upper triangle), matrix t is I.
  auto write_block = [&](int blockno, int k, int offset) {
    const AffineBlock& b = lmi.blocks[static_cast<std::size_t>(k)];
    for (int c = 0; c < b.size; ++c)
      for (int r = 0; r <= c; ++r)
        if (b.F0(r, c) != 0.0)
          out << "0 " << blockno << " " << r + offset + 1 << " " << c + offset + 1 << " " << number(b.F0(r, c)) << "\n";
    for (std::size_t i = 0; i < b.F.size(); ++i)
      for (const auto& e : b.F[i])
        if (e.row <= e.col)
          out << i + 1 << " " << blockno << " " << e.row + offset + 1 << " " << e.col + offset + 1 << " "
              << number(-e.value) << "\n";
    if (b.relaxed)
      for (int r = 0; r < b.size; ++r) out << t_index << " " << blockno << " " << r + offset + 1 << " " << r + offset + 1 << " 1\n";
  };
  int blockno = 1;
  for (const auto& b : blocks) write_block(blockno++, b.lmi_block, 0);
  if (!diagonal.members.empty()) {
    for (std::size_t p = 0; p < diagonal.members.size(); ++p) write_block(blockno, diagonal.members[p], static_cast<int>(p));
    ++blockno;
  }
  if (options.radius_block) {
    // [[R, x^T], [x, R I]] >= 0  <=>  |x|_2 <= R:  G_0 = -R I, G_i = E_{1,i+1} + E_{i+1,1}.
    const std::string R = number(lmi.params.radius);
    for (int r = 1; r <= nx + 1; ++r) out << "0 " << blockno << " " << r << " " << r << " -" << R << "\n";
    for (int i = 0; i < nx; ++i) out << i + 1 << " " << blockno << " 1 " << i + 2 << " 1\n";
  }
  return out.str();
}

}  // namespace helisynth
