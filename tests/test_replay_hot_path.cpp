// The replay's hot path (src/loop/f1_products.hpp) against the Eigen expressions it replaced,
// bit for bit on random inputs, and the shared reference at the sample times (sample_reference)
// against replays that compute their own.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "helisynth/closed_loop.hpp"
#include "helisynth/problem.hpp"
#include "loop/f1_products.hpp"
#include "loop/integrator.hpp"

namespace {

using helisynth::loop::BlockDiagonal;
using helisynth::loop::Mat4;
using helisynth::loop::Trig;
using helisynth::loop::Vec3;
using helisynth::loop::Vec4;

// Bitwise equality (memcmp), so that a difference in the last bit fails; the inputs are
// random and non-zero, so no sign-of-zero case arises.
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

::testing::AssertionResult same_bits(const Vec4& eigen, const double* hot) {
  for (int i = 0; i < 4; ++i) {
    if (!same_bits(eigen(i), hot[i])) {
      return ::testing::AssertionFailure() << "entry " << i << ": Eigen " << eigen(i) << ", hot path "
                                           << hot[i] << " (difference " << eigen(i) - hot[i] << ")";
    }
  }
  return ::testing::AssertionSuccess();
}

class HotPath : public ::testing::Test {
 protected:
  std::mt19937_64 rng{20261220};
  double any(double scale = 1.0) {
    return scale * std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
  }
  Vec4 any4() { return Vec4(any(3), any(3), any(3), any(3)); }
  // Angles inside |theta| < pi/2, as the monitor keeps them.
  Trig any_trig() { return Trig(any(3.0), any(1.5), helisynth::Arithmetic::Portable); }
  BlockDiagonal any_block_diagonal() {
    BlockDiagonal d;
    d.b00 = any(5);
    for (auto& row : d.B)
      for (double& x : row) x = any(5);
    return d;
  }
};

TEST_F(HotPath, F1ProductsAreTheEigenExpressionsBitForBit) {
  for (int trial = 0; trial < 20000; ++trial) {
    const Trig tr = any_trig();
    const Mat4 F = tr.F();
    const Mat4 Finv = helisynth::loop::f1_inverse_of(tr.sphi, tr.cphi, tr.stheta, tr.ctheta);
    const Vec4 v = any4();
    double out[4];
    helisynth::loop::f1_times(tr, v.data(), out);
    ASSERT_TRUE(same_bits(Vec4(F * v), out)) << "f1 v, trial " << trial;
    helisynth::loop::f1_transpose_times(tr, v.data(), out);
    ASSERT_TRUE(same_bits(Vec4(F.transpose() * v), out)) << "f1^T v, trial " << trial;
    helisynth::loop::f1_inverse_times(tr, v.data(), out);
    ASSERT_TRUE(same_bits(Vec4(Finv * v), out)) << "f1^-1 v, trial " << trial;
    // The plant's Euler rates: the lower-right 3 x 3 block times the body rates.
    const Vec3 w = v.tail<3>();
    const Vec3 rates = F.bottomRightCorner<3, 3>() * w;
    double hw[3];
    helisynth::loop::h_times(tr, w.data(), hw);
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(same_bits(rates(i), hw[i])) << "H w, trial " << trial;
  }
}

TEST_F(HotPath, BlockDiagonalProductsAreTheEigenExpressionsBitForBit) {
  for (int trial = 0; trial < 20000; ++trial) {
    const Trig tr = any_trig();
    const BlockDiagonal D = any_block_diagonal();
    const Mat4 M = D.matrix();
    const Vec4 v = any4();
    double out[4];
    D.times(v.data(), out);
    ASSERT_TRUE(same_bits(Vec4(M * v), out)) << "D v, trial " << trial;
    D.transpose_times(v.data(), out);
    ASSERT_TRUE(same_bits(Vec4(M.transpose() * v), out)) << "D^T v, trial " << trial;
    const Mat4 A = M * tr.F();
    const Mat4 hot = D.times_f1(tr).matrix();
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        ASSERT_TRUE(same_bits(A(i, j), hot(i, j)) || (A(i, j) == 0.0 && hot(i, j) == 0.0))
            << "(D f1)(" << i << ", " << j << "), trial " << trial;
    const Mat4 G = Mat4::Random();
    helisynth::loop::mat4_times(G, v.data(), out);
    ASSERT_TRUE(same_bits(Vec4(G * v), out)) << "G v, trial " << trial;
  }
}

TEST_F(HotPath, F2AndGyroscopicTermAreTheEigenExpressions) {
  for (int trial = 0; trial < 20000; ++trial) {
    const Vec3 J(0.01 + std::abs(any()), 0.01 + std::abs(any()), 0.01 + std::abs(any()));
    const Vec4 x2 = any4();
    const Vec3 w = x2.tail<3>();
    const Vec3 g = w.cross(J.cwiseProduct(w));
    Vec4 expected;
    expected << 0.0, -g.cwiseQuotient(J);
    double out[4];
    helisynth::loop::f2(J, x2.data(), out);
    ASSERT_TRUE(same_bits(expected, out)) << "f2, trial " << trial;
  }
}

helisynth::ClosedLoopSpec paper_spec() {
  const helisynth::Problem p = helisynth::load_problem_file(
      std::string(HELISYNTH_SOURCE_DIR) + "/problems/paper-gains-replay.json");
  helisynth::ClosedLoopSpec spec = helisynth::make_closed_loop_spec(
      p, p.gains->L1, p.gains->L2, p.lmi.epsilon[0].value, p.lmi.epsilon[1].value);
  spec.scenario.step = 1e-3;
  spec.scenario.horizon = 4.0;
  return spec;
}

std::string summary_text(const helisynth::SimulationSummary& s) { return helisynth::to_json(s).dump(); }

TEST(SampleReference, HoldsTheReferenceAtEverySampleTime) {
  const helisynth::ClosedLoopSpec spec = paper_spec();
  const auto table = helisynth::sample_reference(spec.scenario);
  ASSERT_TRUE(table);
  ASSERT_EQ(table->at.size(), 4001u);  // 0, 1 ms, ..., 4 s
  for (std::size_t k : {std::size_t{0}, std::size_t{1}, std::size_t{1234}, std::size_t{4000}}) {
    const helisynth::ReferenceSample r = helisynth::reference_at(spec.scenario, static_cast<double>(k) * 1e-3);
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(table->at[k].xd(i), r.xd(i)) << "sample " << k;
      EXPECT_EQ(table->at[k].xd_dot(i), r.xd_dot(i)) << "sample " << k;
      EXPECT_EQ(table->at[k].xd_ddot(i), r.xd_ddot(i)) << "sample " << k;
    }
  }
  EXPECT_TRUE(table->matches(spec.scenario));
}

TEST(SampleReference, ReplayWithTheTableIsTheReplayWithout) {
  helisynth::ClosedLoopSpec spec = paper_spec();
  std::vector<helisynth::Sample> plain, shared;
  const helisynth::SimulationSettings set;
  const helisynth::SimulationSummary a =
      helisynth::simulate(spec, set, [&plain](const helisynth::Sample& s) { plain.push_back(s); });
  spec.sample_reference = helisynth::sample_reference(spec.scenario);
  const helisynth::SimulationSummary b =
      helisynth::simulate(spec, set, [&shared](const helisynth::Sample& s) { shared.push_back(s); });
  EXPECT_EQ(summary_text(a), summary_text(b));
  ASSERT_EQ(plain.size(), shared.size());
  for (std::size_t k = 0; k < plain.size(); ++k) {
    ASSERT_EQ(plain[k].t, shared[k].t);
    ASSERT_EQ(plain[k].xd, shared[k].xd) << "sample " << k;
    ASSERT_EQ(plain[k].u, shared[k].u) << "sample " << k;
  }
}

// The table is read, not merely accepted: a matching table with one sample's reference edited
// shows up in that sample, and only there.
TEST(SampleReference, AMatchingTableIsWhatTheSamplesRead) {
  helisynth::ClosedLoopSpec spec = paper_spec();
  auto edited = std::make_shared<helisynth::SampleReference>(*helisynth::sample_reference(spec.scenario));
  edited->at[500].xd(1) += 0.01;
  spec.sample_reference = edited;
  std::vector<helisynth::Sample> samples;
  helisynth::simulate(spec, {}, [&samples](const helisynth::Sample& s) { samples.push_back(s); });
  ASSERT_GT(samples.size(), 501u);
  EXPECT_EQ(samples[500].xd(1), helisynth::reference_at(spec.scenario, 0.5).xd(1) + 0.01);
  EXPECT_EQ(samples[501].xd(1), helisynth::reference_at(spec.scenario, 0.501).xd(1));
}

TEST(SampleReference, ATableMadeForAnotherScenarioIsIgnored) {
  helisynth::ClosedLoopSpec spec = paper_spec();
  const std::string own = summary_text(helisynth::simulate(spec, {}));
  helisynth::Scenario other = spec.scenario;
  other.reference[1].amplitude *= 1.5;  // a different phi reference, same step and horizon
  spec.sample_reference = helisynth::sample_reference(other);
  ASSERT_FALSE(spec.sample_reference->matches(spec.scenario));
  EXPECT_EQ(summary_text(helisynth::simulate(spec, {})), own);
  other = spec.scenario;
  other.reference[0].phase = -0.0;  // equal to +0 as a number, not as the bits xd is made of
  ASSERT_FALSE(helisynth::sample_reference(other)->matches(spec.scenario));
  other = spec.scenario;
  other.step = 2e-3;
  spec.sample_reference = helisynth::sample_reference(other);
  EXPECT_FALSE(spec.sample_reference->matches(spec.scenario));
  EXPECT_EQ(summary_text(helisynth::simulate(spec, {})), own);
}

// A table made in libm's arithmetic is not read by a portable replay, nor the other way round;
// a table of the replay's own arithmetic is (the sample's reference is that arithmetic's).
TEST(SampleReference, ATableOfTheOtherArithmeticIsIgnored) {
  helisynth::ClosedLoopSpec spec = paper_spec();
  using helisynth::Arithmetic;
  helisynth::SimulationSettings libm;
  libm.arithmetic = Arithmetic::Libm;
  const std::string portable_own = summary_text(helisynth::simulate(spec, {}));
  const std::string libm_own = summary_text(helisynth::simulate(spec, libm));
  auto edited = std::make_shared<helisynth::SampleReference>(*helisynth::sample_reference(spec.scenario, Arithmetic::Libm));
  EXPECT_EQ(edited->arithmetic, Arithmetic::Libm);
  edited->at[500].xd(1) += 0.01;
  spec.sample_reference = edited;
  EXPECT_EQ(summary_text(helisynth::simulate(spec, {})), portable_own);  // ignored
  std::vector<helisynth::Sample> samples;
  helisynth::simulate(spec, libm, [&samples](const helisynth::Sample& s) { samples.push_back(s); });
  ASSERT_GT(samples.size(), 500u);
  EXPECT_EQ(samples[500].xd(1), helisynth::reference_at(spec.scenario, 0.5, Arithmetic::Libm).xd(1) + 0.01);  // read
  spec.sample_reference = helisynth::sample_reference(spec.scenario, Arithmetic::Portable);
  EXPECT_EQ(summary_text(helisynth::simulate(spec, libm)), libm_own);  // the portable table, ignored
  // The libm replay is the C library's: its reference at t is std::sin's, bit for bit.
  const helisynth::ReferenceChannel& c = spec.scenario.reference[1];
  const double arg = c.frequency * 0.5 + c.phase;
  EXPECT_EQ(helisynth::reference_at(spec.scenario, 0.5, Arithmetic::Libm).xd(1), c.offset + c.amplitude * std::sin(arg));
}

TEST(SampleReference, NoTableBeyond200000Samples) {
  helisynth::Scenario sc = paper_spec().scenario;
  sc.horizon = 1000.0;  // 1e6 samples at 1 ms
  EXPECT_FALSE(helisynth::sample_reference(sc));
}

}  // namespace
