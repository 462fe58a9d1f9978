// A sparse Goldfarb-Idnani dual active-set solver for the same projection QP as DualActiveSetQp,
//
//   minimise 1/2 |x - u|^2   subject to   a_i . x >= b_i,
//
// warm-started from a guessed working set W. The dense solver keeps J (n x n) and costs O(n^2)
// for every row it adds, so a component of hundreds of UAVs, re-solved many times a step with
// almost the same active set, spends most of a step re-adding it (circle-256: 2,066 solves of
// 512 columns, 86 ms each). Here every step of the method solves with A_W A_W^T instead, a
// sparse matrix (rows meet only where they share a UAV), by Eigen's SimplicialLDLT:
// - hot start: x = u + A_W^T lambda with A_W A_W^T lambda = b_W - A_W u; rows with lambda <= 0
//   (and rows dependent on the others) leave W until every multiplier is positive. x is then the
//   optimum of the QP of W's rows alone, which is where the dual method may start;
// - then the dual method itself: add the most violated row, stepping partially (dropping the
//   blocking row) as long as needed. The dual objective rises at every step, so it cannot cycle.
//
// It answers only with a certificate: at the end lambda is solved for again on the final W, and
// x is returned as optimal only when every row holds within DualActiveSetQp's tolerance, the
// working rows with equality, and every multiplier is positive: the KKT conditions of this
// strictly convex QP, so x is its unique optimum. Otherwise (the change budget ran out, a
// factorisation failed, the rows seem infeasible) the caller solves with DualActiveSetQp.
#pragma once

#include "dual_active_set_qp.h"

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <chrono>
#include <vector>

namespace ecaso::internal {

enum class WorkingSetOutcome {
  kCertified,     ///< x is the optimum, active() its binding rows
  kNotCertified,  ///< no certificate within the budget; x is meaningless
  kDeadline,      ///< the wall-clock deadline passed
};

class WorkingSetQp {
 public:
  using Clock = std::chrono::steady_clock;

  /// How far a working row may miss equality at the certificate, in the rows' units.
  static constexpr double kEqualityTolerance = DualActiveSetQp::kFeasibilityTolerance;
  /// A pivot of A_W A_W^T below this times the largest marks its row as dependent on the
  /// others (the rows here have norms near 1; an independent row's pivot is far above it).
  static constexpr double kDependentPivot = 1e-9;

  /// `guess`: row indices (repeats and out-of-range entries ignored). At most `max_changes`
  /// additions and drops after the hot start.
  WorkingSetOutcome Solve(const Eigen::VectorXd& u, const std::vector<QpRow>& rows, const std::vector<int>& guess,
                          int max_changes, Clock::time_point deadline, Eigen::VectorXd& x);

  /// After kCertified: the working rows and their multipliers (> 0).
  const std::vector<int>& active() const { return working_; }
  const std::vector<double>& multipliers() const { return multipliers_; }
  /// Factorisations of A_W A_W^T in the last Solve.
  int factorisations() const { return factorisations_; }

 private:
  // Factorises A_W A_W^T for working_, first shedding rows that depend on the others; false when
  // the factorisation fails.
  bool Factorise(const std::vector<QpRow>& rows, int n);
  // The most violated row outside working_ at x, by more than DualActiveSetQp's tolerance, and
  // its slack (< 0); -1 when there is none.
  int MostViolatedOutside(const std::vector<QpRow>& rows, const Eigen::VectorXd& x, double& slack) const;
  // out = (A_W A_W^T)^-1 rhs, with one refinement step.
  bool SolveNormal(const Eigen::VectorXd& rhs, Eigen::VectorXd& out);
  // The multipliers of the equality problem on working_ and its x = u + A_W^T lambda.
  bool SolveEquality(const Eigen::VectorXd& u, const std::vector<QpRow>& rows, Eigen::VectorXd& x);

  std::vector<int> working_;
  std::vector<int> kept_;
  std::vector<char> in_working_;  // per row
  std::vector<double> multipliers_;
  std::vector<std::vector<int>> rows_of_column_;  // per column: positions in working_ of rows touching it
  std::vector<Eigen::Triplet<double>> triplets_;
  Eigen::SparseMatrix<double> normal_matrix_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> factor_;
  Eigen::VectorXd rhs_, solution_, residual_, correction_, lambda_, dual_step_, primal_step_;
  int factorisations_ = 0;
};

}  // namespace ecaso::internal
