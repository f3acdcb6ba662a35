// The dense factorisation behind Ipopt's MA27 interface (src/dense_linear_solver.hpp): the
// calling convention Ipopt relies on (sizes, error flags, inertia, duplicates, 1-based
// triplets in either triangle) on matrices whose inertia is known by construction, and the
// solver as a whole against MUMPS on the bundled problems.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <Eigen/Dense>

#include "solver/dense_solve.hpp"
#include "solver/ipopt/dense_linear_solver.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"

namespace {

using helisynth::detail::fortran_int;
namespace d = helisynth::detail;

struct Triplets {
  fortran_int n = 0;
  std::vector<fortran_int> irn, icn;
  std::vector<double> values;
  void add(int i, int j, double v) {  // 0-based in, 1-based stored
    irn.push_back(i + 1);
    icn.push_back(j + 1);
    values.push_back(v);
  }
  fortran_int nz() const { return static_cast<fortran_int>(values.size()); }
};

// Lower triangle of A; `upper` stores the upper one instead (MA27 accepts either).
Triplets from_dense(const Eigen::MatrixXd& A, bool upper = false) {
  Triplets t;
  t.n = static_cast<fortran_int>(A.rows());
  for (int j = 0; j < A.cols(); ++j)
    for (int i = j; i < A.rows(); ++i) {
      if (upper)
        t.add(j, i, A(i, j));
      else
        t.add(i, j, A(i, j));
    }
  return t;
}

// The sequence Ipopt's Ma27TSolverInterface runs: init, analyse, size the workspaces from
// INFO(5), INFO(6), copy the values to A, factorise, solve each right-hand side.
struct Ma27Run {
  fortran_int icntl[30];
  double cntl[5];
  fortran_int info[20];
  fortran_int nsteps = 0, maxfrt = 0, la = 0, liw = 0;
  std::vector<double> a;
  std::vector<fortran_int> iw, ikeep, iw1;

  void analyse(Triplets& t) {
    d::dense_ma27id(icntl, cntl);
    fortran_int n = t.n, nz = t.nz(), iflag = 0;
    double ops = 0;
    liw = 2 * (2 * nz + 3 * n + 1);
    iw.assign(static_cast<std::size_t>(liw), 0);
    ikeep.assign(static_cast<std::size_t>(3 * n), 0);
    iw1.assign(static_cast<std::size_t>(2 * n), 0);
    d::dense_ma27ad(&n, &nz, t.irn.data(), t.icn.data(), iw.data(), &liw, ikeep.data(), iw1.data(), &nsteps, &iflag,
                    icntl, cntl, info, &ops);
  }
  void allocate(fortran_int la_size, fortran_int liw_size) {
    la = la_size;
    liw = liw_size;
    a.assign(static_cast<std::size_t>(la), 0.0);
    iw.assign(static_cast<std::size_t>(liw), 0);
  }
  void factorise(Triplets& t) {
    std::copy(t.values.begin(), t.values.end(), a.begin());
    fortran_int n = t.n, nz = t.nz();
    d::dense_ma27bd(&n, &nz, t.irn.data(), t.icn.data(), a.data(), &la, iw.data(), &liw, ikeep.data(), &nsteps,
                    &maxfrt, iw1.data(), icntl, cntl, info);
  }
  Eigen::VectorXd solve(const Triplets& t, Eigen::VectorXd b) {
    fortran_int n = t.n;
    std::vector<double> w(static_cast<std::size_t>(std::max<fortran_int>(maxfrt, 1)));
    std::vector<fortran_int> iw1s(static_cast<std::size_t>(std::max<fortran_int>(nsteps, 1)));
    d::dense_ma27cd(&n, a.data(), &la, iw.data(), &liw, w.data(), &maxfrt, b.data(), iw1s.data(), &nsteps, icntl, cntl);
    return b;
  }
};

// A symmetric matrix with the given eigenvalues: Q diag(lambda) Q^T, Q a random orthogonal.
Eigen::MatrixXd with_spectrum(const Eigen::VectorXd& lambda, std::mt19937& rng) {
  std::normal_distribution<double> g;
  const Eigen::Index n = lambda.size();
  Eigen::MatrixXd G(n, n);
  for (Eigen::Index i = 0; i < G.size(); ++i) G.data()[i] = g(rng);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(G).householderQ();
  return Q * lambda.asDiagonal() * Q.transpose();
}

TEST(DenseLinearSolver, InertiaAndSolutionOnMatricesOfKnownSpectrum) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> mag(0.1, 10.0);
  for (int n : {1, 2, 3, 7, 30, 75}) {
    for (int negatives : {0, 1, n / 2, n}) {
      Eigen::VectorXd lambda(n);
      for (int i = 0; i < n; ++i) lambda[i] = (i < negatives ? -1.0 : 1.0) * mag(rng);
      const Eigen::MatrixXd A = with_spectrum(lambda, rng);
      Triplets t = from_dense(A, /*upper=*/negatives % 2 == 1);
      Ma27Run run;
      run.analyse(t);
      ASSERT_EQ(run.info[0], 0);
      run.allocate(run.info[4], run.info[5]);
      run.factorise(t);
      ASSERT_EQ(run.info[0], 0) << "n = " << n;
      EXPECT_EQ(run.info[14], negatives) << "n = " << n;
      Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
      const Eigen::VectorXd x = run.solve(t, b);
      const double cond = lambda.cwiseAbs().maxCoeff() / lambda.cwiseAbs().minCoeff();
      EXPECT_LE((A * x - b).norm(), 1e-13 * cond * (1.0 + b.norm())) << "n = " << n;
    }
  }
}

// The path-following's own dense solves: x = Q diag(1/lambda) Q^T b exactly (a second
// method, from the construction), and a matrix with one negative eigenvalue is refused.
TEST(DenseLinearSolver, SpdSolveMatchesTheSpectralSolutionAndRefusesIndefinite) {
  std::mt19937 rng(20261218);
  std::uniform_real_distribution<double> mag(0.1, 10.0);
  for (int n : {1, 4, 40, 300}) {
    Eigen::VectorXd lambda(n);
    for (int i = 0; i < n; ++i) lambda[i] = mag(rng);
    std::normal_distribution<double> g;
    Eigen::MatrixXd G(n, n);
    for (Eigen::Index i = 0; i < G.size(); ++i) G.data()[i] = g(rng);
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(G).householderQ();
    const Eigen::MatrixXd A = Q * lambda.asDiagonal() * Q.transpose();
    const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
    const Eigen::VectorXd expected = Q * lambda.cwiseInverse().asDiagonal() * (Q.transpose() * b);
    const auto x = d::spd_solve(A, b);
    ASSERT_TRUE(x.has_value()) << "n = " << n;
    EXPECT_LE((*x - expected).norm(), 1e-12 * (1.0 + expected.norm())) << "n = " << n;
    lambda[n / 2] = -1.0;
    EXPECT_FALSE(d::spd_solve(Q * lambda.asDiagonal() * Q.transpose(), b).has_value()) << "n = " << n;
  }
  EXPECT_FALSE(d::spd_solve(Eigen::MatrixXd::Identity(3, 3), Eigen::VectorXd::Ones(2)).has_value());
}

TEST(DenseLinearSolver, ZeroDiagonalNeedsTwoByTwoPivots) {
  // [[0, 1], [1, 0]]: eigenvalues +1 and -1; no 1 x 1 pivot exists, Cholesky fails at once.
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, 1, 0;
  Triplets t = from_dense(A);
  Ma27Run run;
  run.analyse(t);
  run.allocate(run.info[4], run.info[5]);
  run.factorise(t);
  EXPECT_EQ(run.info[0], 0);
  EXPECT_EQ(run.info[14], 1);
  const Eigen::VectorXd x = run.solve(t, Eigen::Vector2d(3.0, 5.0));
  EXPECT_NEAR(x[0], 5.0, 1e-15);
  EXPECT_NEAR(x[1], 3.0, 1e-15);
}

TEST(DenseLinearSolver, DuplicateEntriesAreSummed) {
  // Ipopt hands the Hessian and its diagonal shift as separate triplets on the diagonal.
  Triplets t;
  t.n = 2;
  t.add(0, 0, 1.0);
  t.add(1, 0, 0.5);
  t.add(1, 1, 1.0);
  t.add(0, 0, 3.0);  // A = [[4, 0.5], [0.5, 3]] after summation
  t.add(1, 1, 2.0);
  t.add(0, 1, 0.5);  // the same off-diagonal entry given in the upper triangle
  Ma27Run run;
  run.analyse(t);
  run.allocate(run.info[4], run.info[5]);
  run.factorise(t);
  ASSERT_EQ(run.info[0], 0);
  EXPECT_EQ(run.info[14], 0);
  Eigen::Matrix2d A;
  A << 4, 1, 1, 3;  // hand sum: 0.5 + 0.5 off the diagonal
  const Eigen::Vector2d b(1.0, 2.0);
  const Eigen::VectorXd x = run.solve(t, b);
  EXPECT_LE((A * x - b).norm(), 1e-15);
}

TEST(DenseLinearSolver, SingularMatrixIsFlaggedWithItsRank) {
  // [[1, 1], [1, 1]] has rank 1: the second pivot is exactly zero.
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones(2, 2);
  Triplets t = from_dense(A);
  Ma27Run run;
  run.analyse(t);
  run.allocate(run.info[4], run.info[5]);
  run.factorise(t);
  EXPECT_EQ(run.info[0], 3);
  EXPECT_EQ(run.info[1], 1);
}

TEST(DenseLinearSolver, WorkspaceTooSmallAsksForTheSizeNeeded) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(5, 5);
  Triplets t = from_dense(A);
  Ma27Run run;
  run.analyse(t);
  EXPECT_EQ(run.info[4], t.nz() + 25);  // the values, then the dense 5 x 5 factor
  run.allocate(run.info[4] - 1, run.info[5]);
  run.factorise(t);
  EXPECT_EQ(run.info[0], -4);
  EXPECT_EQ(run.info[1], t.nz() + 25);
  run.allocate(run.info[1], 2);
  run.factorise(t);
  EXPECT_EQ(run.info[0], -3);
}

TEST(DenseLinearSolver, IndexOutOfRangeIsAnAnalysisError) {
  Triplets t;
  t.n = 2;
  t.add(0, 0, 1.0);
  t.add(2, 0, 1.0);  // row 3 of a 2 x 2 matrix
  Ma27Run run;
  run.analyse(t);
  EXPECT_EQ(run.info[0], 1);
}

// The whole solver: the dense factorisation and MUMPS reach the same verdicts, and t* within
// the duality gap of each other (each t is within its gap of t*).
TEST(DenseLinearSolver, AgreesWithMumpsOnTheBundledProblems) {
  for (const char* name : {"aerospace2023", "default", "certified"}) {
    const helisynth::Problem p =
        helisynth::load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + name + ".json");
    const helisynth::Lmi lmi = helisynth::build_lmi(p.lmi);
    for (bool reduce : {true, false}) {
      helisynth::SolverSettings dense, mumps;
      dense.reduce = mumps.reduce = reduce;
      mumps.newton.linear_solver = helisynth::LinearSolver::Mumps;
      const auto a = helisynth::solve_lmi(lmi, helisynth::Objective::Feasibility, dense);
      const auto b = helisynth::solve_lmi(lmi, helisynth::Objective::Feasibility, mumps);
      EXPECT_EQ(a.status, b.status) << name;
      EXPECT_NE(a.status, helisynth::SolveStatus::Inaccurate) << name;
      EXPECT_NEAR(a.t, b.t, a.info.gap + b.info.gap) << name << (reduce ? " reduced" : " full");
      EXPECT_NE(a.info.engine.find("dense"), std::string::npos);
      EXPECT_NE(b.info.engine.find("MUMPS"), std::string::npos);
    }
  }
}

}  // namespace
