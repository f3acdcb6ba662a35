// SDPA sparse format of feasp's program (export.hpp).
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "helisynth/export.hpp"

namespace helisynth {
namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

bool sdpa_radius_block(const Lmi& lmi, const SdpaOptions& options) {
  switch (options.radius) {
    case SdpaOptions::Radius::Keep:
      return true;
    case SdpaOptions::Radius::Omit:
      return false;
    case SdpaOptions::Radius::Auto:
      break;
  }
  return lmi.params.radius < kSdpaRadiusOmitFrom;
}

SdpaStructure sdpa_structure(const Lmi& lmi, bool radius_block) {
  SdpaStructure s;
  s.variables = lmi.variables.count + 1;
  SdpaBlock diagonal;
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    if (lmi.blocks[k].size == 1) {
      diagonal.members.push_back(static_cast<int>(k));
    } else {
      SdpaBlock b;
      b.lmi_block = static_cast<int>(k);
      b.size = lmi.blocks[k].size;
      s.blocks.push_back(b);
    }
  }
  diagonal.size = -static_cast<int>(diagonal.members.size());
  if (!diagonal.members.empty()) s.blocks.push_back(diagonal);
  if (radius_block) {
    SdpaBlock r;
    r.radius = true;
    r.size = s.variables;
    s.blocks.push_back(r);
  }
  return s;
}

std::string to_sdpa(const Lmi& lmi, const SdpaOptions& options) {
  const int nx = lmi.variables.count;
  const int t_index = nx + 1;  // SDPA numbers variables from 1
  const bool with_radius = sdpa_radius_block(lmi, options);
  const SdpaStructure s = sdpa_structure(lmi, with_radius);

  std::ostringstream out;
  // Comment lines (SDPA and CSDP skip lines starting with '"' or '*' before the sizes).
  out << "\"helisynth: feasp program of LMI (31), n = " << lmi.variables.n << ": minimise t s.t. t I - F_k(x) >= 0 "
      << "(relaxed blocks), -F_k(x) >= 0 (eps bounds)\n";
  out << "* variables y = (x, t), t = y_" << t_index << "; x as in the certificate's variables (P1, P2, P3, X, Y, "
      << "gamma, the free eps; P1, P3 upper triangle row by row, P2, X, Y row-major):\n";
  std::string line = "*";
  for (int i = 0; i < nx; ++i) {
    const std::string item = " " + std::to_string(i + 1) + "=" + lmi.variables.names[static_cast<std::size_t>(i)];
    if (line.size() + item.size() > 100) {
      out << line << "\n";
      line = "*";
    }
    line += item;
  }
  out << line << "\n";
  out << "* t* = min t = c'y: CSDP's \"Dual objective value\" (CSDP's y is (x, t)), SDPA's objValPrimal (its xVec)\n";
  out << "* blocks:";
  for (std::size_t i = 0; i < s.blocks.size(); ++i) {
    const SdpaBlock& b = s.blocks[i];
    out << " " << i + 1 << "=";
    if (b.radius) {
      out << "radius";
    } else if (b.lmi_block >= 0) {
      out << lmi.blocks[static_cast<std::size_t>(b.lmi_block)].name;
    } else {
      out << "diag(";
      for (std::size_t p = 0; p < b.members.size(); ++p)
        out << (p ? "," : "") << lmi.blocks[static_cast<std::size_t>(b.members[p])].name;
      out << ")";
    }
  }
  out << "\n";
  if (with_radius) {
    out << "* radius block [[R, x'], [x, R I]] >= 0 (|x|_2 <= R), R = " << number(lmi.params.radius) << "\n";
  } else {
    out << "* no radius block: lmi.radius = " << number(lmi.params.radius)
        << (lmi.params.radius >= kSdpaRadiusOmitFrom ? " >= 1e6 is left out (it only spoils the solvers' scaling; "
                                                       "export --radius keeps it)"
                                                     : " left out by --no-radius")
        << "; helisynth verify still checks |x|_2 <= R\n";
  }
  // Bare numbers on the size lines, the form every SDPA-format reader accepts.
  out << nx + 1 << "\n" << s.blocks.size() << "\n";
  for (const auto& b : s.blocks) out << b.size << " ";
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
  for (const auto& b : s.blocks) {
    if (b.radius) {
      // [[R, x^T], [x, R I]] >= 0  <=>  |x|_2 <= R:  G_0 = -R I, G_i = E_{1,i+1} + E_{i+1,1}.
      const std::string R = number(lmi.params.radius);
      for (int r = 1; r <= nx + 1; ++r) out << "0 " << blockno << " " << r << " " << r << " -" << R << "\n";
      for (int i = 0; i < nx; ++i) out << i + 1 << " " << blockno << " 1 " << i + 2 << " 1\n";
    } else if (b.lmi_block >= 0) {
      write_block(blockno, b.lmi_block, 0);
    } else {
      for (std::size_t p = 0; p < b.members.size(); ++p) write_block(blockno, b.members[p], static_cast<int>(p));
    }
    ++blockno;
  }
  return out.str();
}

}  // namespace helisynth
