// A dense Goldfarb-Idnani dual active-set solver for the projection QP
//
//   minimise 1/2 |x - u|^2   subject to   a_i . x >= b_i,  i = 0 .. m-1,
//
// x, u in R^n. The step planner's convex form is exactly this once the speed and progress discs
// are inscribed polygons (the objective sum |p + v tau - T|^2 is 2 tau^2 times 1/2 |v - g|^2 up
// to a constant). The method is exact for strictly convex QPs: it starts at the unconstrained
// minimum u, adds one violated row at a time and keeps the dual feasible, so it ends optimal or
// proves the rows infeasible. Each row has at most six nonzeros (two UAVs, three axes in 3D), which
// the violation scan and J^T a use; J (n x n) and R (active x active) are dense and are kept,
// with their capacity, between solves: a solve allocates nothing once the sizes have been seen.
#pragma once

#include <Eigen/Core>

#include <array>
#include <chrono>
#include <vector>

namespace ecaso::internal {

/// One row a . x >= rhs with up to six nonzeros (two UAVs' two axes and a slack, or in 3D their
/// three axes); columns must be distinct.
struct QpRow {
  static constexpr int kCapacity = 6;
  int count = 0;
  std::array<int, kCapacity> column{};
  std::array<double, kCapacity> value{};
  double rhs = 0.0;

  void Add(int col, double val) {
    column[count] = col;
    value[count] = val;
    ++count;
  }
  double Dot(const Eigen::VectorXd& x) const {
    double total = 0.0;
    for (int t = 0; t < count; ++t) total += value[t] * x[column[t]];
    return total;
  }
};

/// Rows first .. first + count - 1 are faces of a convex polygon in one UAV's velocity v (the
/// two columns `column`, `column` + 1, with v = to_velocity x[column..column+1]) that contains the
/// disc |v - centre| <= inner_radius. While x is inside that disc none of them is violated, so the
/// violation scan skips them: the answer, and the order rows enter in, are those of a full scan.
///
/// When `faces` > 0 the group is (a subset of) a regular polygon about `centre`: face j of
/// `faces`, j in [0, faces) minus the gap [gap_begin, gap_end), is row first + j (less the gap's
/// width past it), with outward unit normal at angle pi (2 j + 1) / faces from `frame` (a unit
/// vector) and the same apothem, inner_radius. The most violated face is then the one nearest in
/// angle to v - centre, so the scan reads that face and its two neighbours instead of all of
/// them, and falls back to all of them when that face lies in the gap.
struct QpRowGroup {
  int first = 0;
  int count = 0;
  int column = 0;
  Eigen::Matrix2d to_velocity = Eigen::Matrix2d::Identity();
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double inner_radius = 0.0;
  int faces = 0;
  Eigen::Vector2d frame = Eigen::Vector2d(1.0, 0.0);
  int gap_begin = 0;
  int gap_end = 0;
};

enum class QpStatus {
  kOptimal,         ///< x is optimal within the tolerances below
  kInfeasible,      ///< the rows have no common point (a dual ray was found)
  kIterationLimit,  ///< the iteration budget ran out; x is not feasible
  kDeadline,        ///< the wall-clock deadline passed; x is not feasible
  kNumerical,       ///< a row was numerically dependent on the active ones at a full step
  kTooLarge,        ///< not attempted: the dense workspace would exceed the planner's memory bound
};
const char* AsString(QpStatus status);

class DualActiveSetQp {
 public:
  using Clock = std::chrono::steady_clock;

  /// Row violations below this count as satisfied, in the rows' own units.
  static constexpr double kFeasibilityTolerance = 1e-10;
  /// |projection of a new row's normal on the null space of the active ones|^2 below this means
  /// the row is linearly dependent on them: only the dual moves (Goldfarb-Idnani's "step in dual
  /// space"). Normals have norms between 1 and sqrt(2) here. WorkingSetQp uses it too.
  static constexpr double kDependentNormSquared = 1e-14;

  /// Solves from scratch. x is resized to u.size(). At most max_iterations active-set changes.
  QpStatus Solve(const Eigen::VectorXd& u, const std::vector<QpRow>& rows, int max_iterations,
                 Clock::time_point deadline, Eigen::VectorXd& x);
  /// The same, with `groups` (disjoint, in increasing `first`) telling the scan which rows it may skip.
  QpStatus Solve(const Eigen::VectorXd& u, const std::vector<QpRow>& rows, const std::vector<QpRowGroup>& groups,
                 int max_iterations, Clock::time_point deadline, Eigen::VectorXd& x);

  /// After kOptimal: the active rows and their multipliers (>= 0), x = u + sum_i lambda_i a_i.
  const std::vector<int>& active() const { return active_; }
  const std::vector<double>& multipliers() const { return multipliers_; }
  int iterations() const { return iterations_; }

 private:
  void ComputeD(const QpRow& row, int n);
  // The most violated inactive row of rows[first, end), into (violation, index).
  void ScanRows(const std::vector<QpRow>& rows, const Eigen::VectorXd& x, int first, int end, double& violation,
                int& index) const;
  // The same for a regular-polygon group, v - centre = w outside its inner disc; false when the
  // nearest face is in the gap (then the caller scans the group's rows).
  bool ScanPolygonFaces(const std::vector<QpRow>& rows, const Eigen::VectorXd& x, const QpRowGroup& group,
                        const Eigen::Vector2d& w, double& violation, int& index) const;
  bool AddToFactorization(int n);
  void DropFromFactorization(int position, int n);

  Eigen::MatrixXd j_storage_;  // J = L^-T Q, n x n (L = I here)
  Eigen::MatrixXd r_storage_;  // upper triangular, active x active
  Eigen::VectorXd d_, z_, r_, slack_;
  std::vector<int> active_;
  std::vector<double> multipliers_;
  std::vector<char> in_active_;
  double r_norm_ = 1.0;
  int iterations_ = 0;
};

}  // namespace ecaso::internal
