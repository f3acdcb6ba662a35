// Clearance campaigns, the numbers under them: the generator of MODEL.md section 8 against an
// independent Python implementation (scripts/reference_campaign.py), a chi-square test of its
// uniformity, the Clopper-Pearson bound against scipy and a binomial-tail bisection, and the
// sample count of MODEL.md's worked example.
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <boost/math/distributions/chi_squared.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "helisynth/campaign.hpp"
#include "helisynth/error.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

json reference() {
  std::ifstream in(std::string(HELISYNTH_SOURCE_DIR) + "/tests/data/reference_campaign.json");
  return json::parse(in);
}

TEST(CampaignGenerator, DrawsEqualThePythonImplementationBitForBit) {
  const json ref = reference();
  ASSERT_GE(ref["draws"].size(), 32u);
  for (const json& d : ref["draws"]) {
    const std::uint64_t seed = std::stoull(d["seed"].get<std::string>());
    const std::uint64_t i = d["sample"].get<std::uint64_t>(), k = d["k"].get<std::uint64_t>();
    SCOPED_TRACE("seed " + d["seed"].get<std::string>() + " sample " + std::to_string(i) + " k " + std::to_string(k));
    EXPECT_EQ(campaign_bits(seed, i, k), std::stoull(d["z"].get<std::string>()));
    const double U = campaign_uniform(seed, i, k);
    EXPECT_EQ(U, d["U"].get<double>());
    for (std::size_t r = 0; r < ref["ranges"].size(); ++r) {
      const double lo = ref["ranges"][r][0].get<double>(), hi = ref["ranges"][r][1].get<double>();
      EXPECT_EQ(campaign_value(lo, hi, U), d["values"][r].get<double>());
    }
  }
}

TEST(CampaignGenerator, SeedZeroStartsTheStandardSplitMix64Sequence) {
  // Vigna's splitmix64.c seeded with 0: first outputs 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4.
  EXPECT_EQ(campaign_bits(0, 0, 0), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(campaign_bits(0, 0, 1), 0x6E789E6AA1B965F4ull);
  // Sample 1 starts at the 65537th output.
  EXPECT_EQ(campaign_bits(7, 1, 0), campaign_bits(7, 0, 65536));
}

TEST(CampaignGenerator, TenToTheFiveDrawsPassAChiSquareTestOfUniformity) {
  constexpr int kBins = 100;
  constexpr std::size_t kDraws = 100000;
  const double critical = boost::math::quantile(boost::math::chi_squared(kBins - 1), 0.999);
  EXPECT_NEAR(critical, reference()["chi2_999_dof99"].get<double>(), 1e-9 * critical);
  for (const std::uint64_t seed : {std::uint64_t{0}, std::uint64_t{20261219}}) {
    // Draws over samples and over k within a sample: 1000 samples of 100 draws.
    std::vector<double> count(kBins, 0.0);
    for (std::size_t n = 0; n < kDraws; ++n) {
      const double U = campaign_uniform(seed, n / 100, n % 100);
      ASSERT_GE(U, 0.0);
      ASSERT_LT(U, 1.0);
      count[static_cast<std::size_t>(U * kBins)] += 1.0;
    }
    const double expected = static_cast<double>(kDraws) / kBins;
    double chi2 = 0.0;
    for (const double c : count) chi2 += (c - expected) * (c - expected) / expected;
    EXPECT_LT(chi2, critical) << "seed " << seed;
    EXPECT_GT(chi2, 50.0) << "seed " << seed << ": too uniform for random draws";
  }
}

TEST(CampaignBound, EqualsScipyAndTheBinomialTailOrTheClosedForm) {
  const json ref = reference();
  ASSERT_EQ(ref["bounds"].size(), 24u);
  for (const json& b : ref["bounds"]) {
    const std::size_t k = b["k"], N = b["N"];
    const double beta = b["beta"], scipy = b["scipy"];
    SCOPED_TRACE("k " + std::to_string(k) + " N " + std::to_string(N) + " beta " + std::to_string(beta));
    const double bound = clopper_pearson_upper(k, N, beta);
    // scipy sees 1 - beta rounded: about 5e-11 relative in beta = 1e-6 (reference_campaign.py).
    EXPECT_NEAR(bound, scipy, 1e-9 * scipy);
    const double second = b["bisection"].is_null() ? b["closed"].get<double>() : b["bisection"].get<double>();
    EXPECT_NEAR(bound, second, 1e-12 * second);
  }
}

TEST(CampaignBound, SpecialCasesAndBadInput) {
  EXPECT_EQ(clopper_pearson_upper(7, 7, 0.05), 1.0);
  // k = 0: 1 - beta^(1/N); N = 1: 1 - beta.
  EXPECT_DOUBLE_EQ(clopper_pearson_upper(0, 1, 0.05), 0.95);
  EXPECT_THROW(clopper_pearson_upper(0, 0, 0.05), InputError);
  EXPECT_THROW(clopper_pearson_upper(3, 2, 0.05), InputError);
  EXPECT_THROW(clopper_pearson_upper(0, 5, 0.0), InputError);
  EXPECT_THROW(clopper_pearson_upper(0, 5, 1.0), InputError);
}

TEST(CampaignSampleCount, MatchesTheReferenceAndModelsWorkedExample) {
  EXPECT_EQ(samples_for(1e-3, 1e-6), 13809u);  // MODEL.md section 8
  const json ref = reference();  // named: a range-for over reference()[...] would dangle
  for (const json& c : ref["sample_counts"]) {
    EXPECT_EQ(samples_for(c["p"], c["beta"]), c["N"].get<std::size_t>());
    // N samples without a violation give a bound of at most p, N - 1 do not.
    const std::size_t N = c["N"];
    EXPECT_LE(clopper_pearson_upper(0, N, c["beta"]), c["p"].get<double>());
    EXPECT_GT(clopper_pearson_upper(0, N - 1, c["beta"]), c["p"].get<double>());
  }
  EXPECT_THROW(samples_for(0.0, 0.05), InputError);
  EXPECT_THROW(samples_for(1.0, 0.05), InputError);
}

}  // namespace
}  // namespace helisynth
