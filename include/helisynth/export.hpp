#pragma once
// Export of feasp's program for LMI (31) to other solvers' input formats, of a certificate's
// gains to flight code, and import of another solver's point back into a certificate.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"

namespace helisynth {

/// From this radius on, the radius block is left out of the SDPA file by default: the tool's
/// own points have |x|_2 far below it, and at the bundled problems' R = 1e9 the block ruins the
/// other solvers' scaling (CSDP reported "Success" for a point that violates the LMI by 0.056).
inline constexpr double kSdpaRadiusOmitFrom = 1e6;

struct SdpaOptions {
  enum class Radius {
    Auto,  // the block [[R, x^T], [x, R I]] >= 0 (|x|_2 <= R) only when R < kSdpaRadiusOmitFrom
    Keep,  // always
    Omit,  // never
  };
  Radius radius = Radius::Auto;
};

/// The SDPA blocks of the exported program, in file order: each matrix block of the LMI
/// (lmi_block >= 0), then one diagonal block gathering the 1 x 1 LMI blocks (`members`, one
/// diagonal position each), then the radius block when it is written (size count + 1).
struct SdpaBlock {
  int lmi_block = -1;        // >= 0: one LMI matrix block
  std::vector<int> members;  // the diagonal block: LMI block indices
  bool radius = false;       // the radius block
  int size = 0;              // SDPA block size (negative for the diagonal block)
};
struct SdpaStructure {
  int variables = 0;  // m = lmi.variables.count + 1: (x, t)
  std::vector<SdpaBlock> blocks;
};
SdpaStructure sdpa_structure(const Lmi& lmi, bool radius_block);
bool sdpa_radius_block(const Lmi& lmi, const SdpaOptions& options);

/// feasp's program  minimise t  s.t.  t I - F_k(x) >= 0 (relaxed blocks), -F_k(x) >= 0 (hard
/// eps bounds), optionally the radius block, in SDPA sparse format (".dat-s"), which SDPA
/// and CSDP read:  minimise c^T y  s.t.  sum_i y_i G_i - G_0 >= 0  with y = (x, t), so
/// G_i = -F_ki (and I in the relaxed blocks for t), G_0 = F_k0, c = e_t. The 1 x 1 blocks
/// (gamma, eps bounds) form one diagonal block. Entries are the upper triangles, 1-based,
/// written with 17 significant digits. The comment lines at the top name the blocks, the
/// variable order, the radius rule and which objective of CSDP and SDPA is t*.
std::string to_sdpa(const Lmi& lmi, const SdpaOptions& options = {});

/// Flight-code formats of a feasible certificate's gains.
enum class GainFormat { C, Yaml, Matlab };

/// The gain file of the certificate document `certificate` (read with certificate_from_json;
/// its embedded problem with problem_from_json): L1, L2, the controller's k1, k2, kb1, kb2
/// (when the problem has one), the solved eps1, eps2, the nominal airframe, the certified
/// boxes (lmi.lipschitz rates and attitude, or none), the form, the problem digest,
/// `certificate_sha256` (of the file's bytes) and the tool versions, with units. Every number
/// is exact: hexadecimal floating literals in C, shortest round-trip decimals in YAML and
/// MATLAB. InputError (path "/status") for a certificate that is not feasible.
std::string gains_export(const nlohmann::json& certificate, GainFormat format,
                         const std::string& certificate_sha256);

/// Shortest decimal that reads back (strtod) as exactly v, always with a '.' and, when there is
/// an exponent, a signed one ("1.0", "1.0e-05", "0.1"): a float in YAML 1.1 and 1.2 alike.
std::string shortest_decimal(double v);

/// The bytes of a regular file (not a FIFO, device or folder), at most `max_bytes`:
/// InputError (path "") naming the file otherwise. For the digests of the files read.
std::string read_file_bytes(const std::string& path, std::uintmax_t max_bytes = std::uintmax_t{256} << 20);

/// The problem of `doc`: a certificate's (recognised by "format": "helisynth-certificate";
/// read with certificate_from_json, then its embedded problem, errors under "/problem"), or
/// `doc` read as a problem file. What export --format sdpa and import take.
Problem problem_of_document(const nlohmann::json& doc);

/// A primal point (and, when the file has one, the dual matrices) read from another solver's
/// answer to the program of to_sdpa.
struct ExternalSolution {
  std::string solver;                 // "csdp" or "sdpa"
  Eigen::VectorXd y;                  // (x, t), the export's variable order
  std::vector<Eigen::MatrixXd> dual;  // per SDPA block (its Y / CSDP's X); empty: none in the file
  std::string note;                   // e.g. SDPA's phase and objective values
};

/// Reads CSDP's solution file (csdp FILE.dat-s SOLUTION): line 1 the vector y, then
/// "matno blkno i j value" with matno 1 for Z and 2 for X (upper triangles). InputError
/// (path "") naming `name` and the line for a truncated or malformed file or a wrong count.
ExternalSolution read_csdp_solution(const std::string& text, const SdpaStructure& s, const std::string& name);

/// Reads SDPA's output file (sdpa -ds FILE.dat-s -o OUT): xVec, and yMat as the dual.
ExternalSolution read_sdpa_output(const std::string& text, const SdpaStructure& s, const std::string& name);

/// The import's result: the certificate document and its status.
struct ImportedCertificate {
  nlohmann::json certificate;
  std::string status;   // "feasible", "infeasible" or "inaccurate"
  double t = 0.0;       // max lambda_max of the relaxed blocks at x, recomputed
  std::string summary;  // one line for the log
};

/// The certificate of the point x of `solution` for `problem` (the export's variable order,
/// build_lmi(problem.lmi)), with solver {name: "external", file_sha256}. The rule: every
/// block's lambda_max is recomputed at x; feasible when max over the relaxed blocks (t) < 0
/// and every hard eps bound holds; else infeasible when the file's dual matrices, mapped onto
/// the LMI blocks (radius block dropped), give sum_k <Z_k, F_k0> > 0; else inaccurate. Verify
/// then proves or rejects the claim; nothing the external solver said is relied on.
ImportedCertificate import_certificate(const Problem& problem, const ExternalSolution& solution,
                                       const std::string& file_sha256);

}  // namespace helisynth
