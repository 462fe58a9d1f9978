#include "working_set_qp.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ecaso::internal {

bool WorkingSetQp::Factorise(const std::vector<QpRow>& rows, int n) {
  if (static_cast<int>(rows_of_column_.size()) < n) rows_of_column_.resize(static_cast<std::size_t>(n));
  for (;;) {
    const int size = static_cast<int>(working_.size());
    if (size == 0) return true;
    // A_W A_W^T: rows meet only where they share a column, so its entries come from the rows
    // touching each column; the lower triangle is what SimplicialLDLT reads.
    for (int c = 0; c < n; ++c) rows_of_column_[static_cast<std::size_t>(c)].clear();
    triplets_.clear();
    for (int p = 0; p < size; ++p) {
      const QpRow& row = rows[static_cast<std::size_t>(working_[static_cast<std::size_t>(p)])];
      for (int t = 0; t < row.count; ++t) {
        std::vector<int>& touching = rows_of_column_[static_cast<std::size_t>(row.column[t])];
        for (const int q : touching) {
          const QpRow& other = rows[static_cast<std::size_t>(working_[static_cast<std::size_t>(q)])];
          for (int s = 0; s < other.count; ++s)
            if (other.column[s] == row.column[t]) triplets_.emplace_back(p, q, row.value[t] * other.value[s]);
        }
        touching.push_back(p);
        triplets_.emplace_back(p, p, row.value[t] * row.value[t]);
      }
    }
    normal_matrix_.resize(size, size);
    normal_matrix_.setFromTriplets(triplets_.begin(), triplets_.end());
    factor_.compute(normal_matrix_);
    ++factorisations_;
    if (factor_.info() != Eigen::Success) return false;
    // A dependent row leaves a pivot of ~0 (P A P^T = L D L^T: row p sits at P(p)).
    const Eigen::VectorXd& pivots = factor_.vectorD();
    const double largest = pivots.cwiseAbs().maxCoeff();
    const auto& order = factor_.permutationP().indices();
    kept_.clear();
    for (int p = 0; p < size; ++p) {
      const int row = working_[static_cast<std::size_t>(p)];
      if (std::abs(pivots[order[p]]) > kDependentPivot * largest) kept_.push_back(row);
      else in_working_[static_cast<std::size_t>(row)] = 0;
    }
    if (static_cast<int>(kept_.size()) == size) return true;
    working_.swap(kept_);
  }
}

bool WorkingSetQp::SolveNormal(const Eigen::VectorXd& rhs, Eigen::VectorXd& out) {
  out = factor_.solve(rhs);
  if (factor_.info() != Eigen::Success || !out.allFinite()) return false;
  residual_ = rhs - normal_matrix_.selfadjointView<Eigen::Lower>() * out;
  correction_ = factor_.solve(residual_);
  if (!correction_.allFinite()) return false;
  out += correction_;
  return true;
}

bool WorkingSetQp::SolveEquality(const Eigen::VectorXd& u, const std::vector<QpRow>& rows, Eigen::VectorXd& x) {
  const int size = static_cast<int>(working_.size());
  x = u;
  lambda_.setZero(size);
  if (size == 0) return true;
  rhs_.resize(size);
  for (int p = 0; p < size; ++p) {
    const QpRow& row = rows[static_cast<std::size_t>(working_[static_cast<std::size_t>(p)])];
    rhs_[p] = row.rhs - row.Dot(u);
  }
  if (!SolveNormal(rhs_, lambda_)) return false;
  for (int p = 0; p < size; ++p) {
    const QpRow& row = rows[static_cast<std::size_t>(working_[static_cast<std::size_t>(p)])];
    for (int t = 0; t < row.count; ++t) x[row.column[t]] += lambda_[p] * row.value[t];
  }
  return x.allFinite();
}

int WorkingSetQp::MostViolatedOutside(const std::vector<QpRow>& rows, const Eigen::VectorXd& x, double& slack) const {
  int worst = -1;
  slack = -DualActiveSetQp::kFeasibilityTolerance;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (in_working_[i]) continue;
    const double s = rows[i].Dot(x) - rows[i].rhs;
    if (s < slack) slack = s, worst = static_cast<int>(i);
  }
  return worst;
}

WorkingSetOutcome WorkingSetQp::Solve(const Eigen::VectorXd& u, const std::vector<QpRow>& rows,
                                      const std::vector<int>& guess, int max_changes, Clock::time_point deadline,
                                      Eigen::VectorXd& x) {
  const int n = static_cast<int>(u.size());
  const int m = static_cast<int>(rows.size());
  factorisations_ = 0;
  in_working_.assign(static_cast<std::size_t>(m), 0);
  working_.clear();
  for (const int i : guess)
    if (i >= 0 && i < m && !in_working_[static_cast<std::size_t>(i)]) {
      in_working_[static_cast<std::size_t>(i)] = 1;
      working_.push_back(i);
    }
  // Hot start: shed the rows whose multipliers are not positive until all are.
  for (;;) {
    if (Clock::now() >= deadline) return WorkingSetOutcome::kDeadline;
    if (!Factorise(rows, n) || !SolveEquality(u, rows, x)) return WorkingSetOutcome::kNotCertified;
    kept_.clear();
    for (std::size_t p = 0; p < working_.size(); ++p) {
      if (lambda_[static_cast<Eigen::Index>(p)] > 0.0) kept_.push_back(working_[p]);
      else in_working_[static_cast<std::size_t>(working_[p])] = 0;
    }
    if (kept_.size() == working_.size()) break;
    working_.swap(kept_);
  }
  multipliers_.assign(lambda_.data(), lambda_.data() + lambda_.size());

  int changes = 0;
  for (;;) {
    // The most violated row outside W; none: the answer is certified below.
    double slack = 0.0;
    const int added = MostViolatedOutside(rows, x, slack);
    if (added < 0) break;
    const QpRow& row = rows[static_cast<std::size_t>(added)];
    double added_multiplier = 0.0;
    for (;;) {
      if (++changes > max_changes) return WorkingSetOutcome::kNotCertified;
      if (Clock::now() >= deadline) return WorkingSetOutcome::kDeadline;
      const int size = static_cast<int>(working_.size());
      // Dual step r = (A_W A_W^T)^-1 A_W a, primal step z = a - A_W^T r (a's part off W's span).
      dual_step_.setZero(size);
      if (size > 0) {
        rhs_.resize(size);
        for (int p = 0; p < size; ++p) {
          const QpRow& other = rows[static_cast<std::size_t>(working_[static_cast<std::size_t>(p)])];
          double dot = 0.0;
          for (int s = 0; s < other.count; ++s)
            for (int t = 0; t < row.count; ++t)
              if (other.column[s] == row.column[t]) dot += other.value[s] * row.value[t];
          rhs_[p] = dot;
        }
        if (!SolveNormal(rhs_, dual_step_)) return WorkingSetOutcome::kNotCertified;
      }
      primal_step_.setZero(n);
      for (int t = 0; t < row.count; ++t) primal_step_[row.column[t]] += row.value[t];
      for (int p = 0; p < size; ++p) {
        const QpRow& other = rows[static_cast<std::size_t>(working_[static_cast<std::size_t>(p)])];
        for (int s = 0; s < other.count; ++s) primal_step_[other.column[s]] -= dual_step_[p] * other.value[s];
      }
      const double d2_squared = row.Dot(primal_step_);
      double partial = std::numeric_limits<double>::infinity();
      int drop = -1;
      for (int p = 0; p < size; ++p)
        if (dual_step_[p] > 0.0 && multipliers_[static_cast<std::size_t>(p)] / dual_step_[p] < partial)
          partial = multipliers_[static_cast<std::size_t>(p)] / dual_step_[p], drop = p;
      const double full = d2_squared > DualActiveSetQp::kDependentNormSquared ? -slack / d2_squared
                                                             : std::numeric_limits<double>::infinity();
      const double step = std::min(partial, full);
      if (!std::isfinite(step)) return WorkingSetOutcome::kNotCertified;  // infeasible: the dense solver says so
      for (int p = 0; p < size; ++p) multipliers_[static_cast<std::size_t>(p)] -= step * dual_step_[p];
      added_multiplier += step;
      if (std::isfinite(full)) {
        x += step * primal_step_;
        slack += step * d2_squared;
      }
      const bool full_step = full <= partial;
      if (full_step) {
        working_.push_back(added);
        multipliers_.push_back(added_multiplier);
        in_working_[static_cast<std::size_t>(added)] = 1;
      } else {
        in_working_[static_cast<std::size_t>(working_[static_cast<std::size_t>(drop)])] = 0;
        working_.erase(working_.begin() + drop);
        multipliers_.erase(multipliers_.begin() + drop);
      }
      // The dual method never makes W dependent; a row shed here means the rounding did.
      if (!Factorise(rows, n) || working_.size() != multipliers_.size()) return WorkingSetOutcome::kNotCertified;
      if (full_step) break;
    }
  }

  // The certificate, from the final W alone: the multipliers solved for again and all positive,
  // the working rows held with equality and every other row within the tolerance.
  if (!SolveEquality(u, rows, x)) return WorkingSetOutcome::kNotCertified;
  for (std::size_t p = 0; p < working_.size(); ++p) {
    if (!(lambda_[static_cast<Eigen::Index>(p)] > 0.0)) return WorkingSetOutcome::kNotCertified;
    const QpRow& row = rows[static_cast<std::size_t>(working_[p])];
    if (std::abs(row.Dot(x) - row.rhs) > kEqualityTolerance) return WorkingSetOutcome::kNotCertified;
  }
  double slack = 0.0;
  if (MostViolatedOutside(rows, x, slack) >= 0) return WorkingSetOutcome::kNotCertified;
  multipliers_.assign(lambda_.data(), lambda_.data() + lambda_.size());
  return WorkingSetOutcome::kCertified;
}

}  // namespace ecaso::internal
