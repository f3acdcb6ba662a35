// The statistics of a campaign (MODEL.md section 8): the one-sided Clopper-Pearson bound and
// the sample count that gives a stated bound.
#include <cmath>
#include <string>

#include <boost/math/special_functions/beta.hpp>

#include "formats/format.hpp"
#include "helisynth/campaign.hpp"
#include "helisynth/error.hpp"

namespace helisynth {

namespace {

void check_beta(double beta) {
  if (!(beta > 0.0 && beta < 1.0)) {
    throw InputError("", "the confidence 1 - beta needs 0 < beta < 1, got beta = " + detail::num6(beta));
  }
}

}  // namespace

double clopper_pearson_upper(std::size_t violations, std::size_t samples, double beta) {
  check_beta(beta);
  if (samples == 0 || violations > samples) {
    throw InputError("", "Clopper-Pearson bound: need 0 <= k <= N and N >= 1, got k = " + std::to_string(violations) +
                             ", N = " + std::to_string(samples));
  }
  if (violations == samples) return 1.0;
  const double n = static_cast<double>(samples);
  // 1 - beta^(1/N) without the cancellation of 1 - (a number near 1).
  if (violations == 0) return -std::expm1(std::log(beta) / n);
  const double k = static_cast<double>(violations);
  // BetaInv(1 - beta; k + 1, N - k), as the x with 1 - I_x(k + 1, N - k) = beta: the
  // complement keeps the digits of a small beta that 1 - beta would round away.
  return boost::math::ibetac_inv(k + 1.0, n - k, beta);
}

std::size_t samples_for(double p, double beta) {
  check_beta(beta);
  if (!(p > 0.0 && p < 1.0)) throw InputError("", "--probability must be in (0, 1), got " + detail::num6(p));
  const double n = std::ceil(std::log(beta) / std::log1p(-p));
  if (!(n <= static_cast<double>(kMaxCampaignSamples))) {
    throw InputError("", "--probability " + detail::num6(p) + " at this confidence needs " + detail::num6(n) +
                             " samples, more than a campaign can draw");
  }
  return static_cast<std::size_t>(n);
}

}  // namespace helisynth
