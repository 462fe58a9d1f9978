#include "planners/nlp/ipopt_step_nlp_internal.h"

#include <algorithm>

namespace ecaso::internal {

using Ipopt::Index;
using Ipopt::Number;

void StepNlp::Configure(const StepProblem* problem, SeparationRow row, double slack_penalty,
                        const std::vector<Vec2>& start, double obstacle_slack_penalty) {
  problem_ = problem;
  row_ = row;
  slack_penalty_ = slack_penalty;
  obstacle_slack_penalty_ = obstacle_slack_penalty;
  rows_.clear();
  for (const PlanningUav& uav : problem->uavs) rows_.emplace_back(uav, problem->tau, ProgressScaling::kSquared);
  start_.assign(2 * problem->uavs.size() + slack_count() + keep_out_slack_count(), 0.0);
  for (std::size_t k = 0; k < start.size(); ++k) {
    start_[2 * k] = start[k].x();
    start_[2 * k + 1] = start[k].y();
  }
  // A run that ends before finalize_solution must not hand back the previous run's answer.
  solution_.clear();
  status_ = Ipopt::INTERNAL_ERROR;
  deadline_ = std::chrono::steady_clock::time_point::max();
  deadline_hit_ = false;
}

Vec2 StepNlp::Mu(const Number* x, const PairConstraint& pair, double fraction) const {
  return (problem_->uavs[pair.a].position - problem_->uavs[pair.b].position) +
         (Velocity(x, pair.a) - Velocity(x, pair.b)) * (fraction * problem_->tau);
}

bool StepNlp::get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = 2 * uav_count() + slack_count() + keep_out_slack_count();
  m = 2 * uav_count() + separation_rows() + keep_out_count();
  nnz_jac_g = 4 * uav_count() + 4 * separation_rows() + slack_count() + 2 * keep_out_count() + keep_out_slack_count();
  nnz_h_lag = 2 * uav_count() + 2 * exact_rows();
  index_style = TNLP::C_STYLE;
  return true;
}

bool StepNlp::get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) {
  const int K = uav_count();
  for (int k = 0; k < K; ++k) {
    const UavRows& rows = rows_[k];
    x_l[2 * k] = x_l[2 * k + 1] = -rows.VelocityBound();
    x_u[2 * k] = x_u[2 * k + 1] = rows.VelocityBound();
    g_l[k] = -kSolverInfinity;
    g_u[k] = rows.ProgressUpper();
    g_l[K + k] = -kSolverInfinity;
    g_u[K + k] = rows.SpeedUpper();
  }
  for (int j = 0; j < slack_count(); ++j) {
    x_l[2 * K + j] = 0.0;
    x_u[2 * K + j] = kSolverInfinity;
  }
  for (int r = 0; r < separation_rows(); ++r) {
    const double required = RowPair(r).required;
    g_l[2 * K + r] = row_ == SeparationRow::kExact ? required * required : required;
    g_u[2 * K + r] = kSolverInfinity;
  }
  for (int q = 0; q < keep_out_count(); ++q) {
    const ObstacleRow& keep_out = problem_->obstacle_rows[q];
    const int column = first_keep_out_slack() + q;
    if (q < keep_out_slack_count()) x_l[column] = 0.0, x_u[column] = kSolverInfinity;
    g_l[first_keep_out_row() + q] = keep_out.offset - keep_out.normal.dot(problem_->uavs[keep_out.uav].position);
    g_u[first_keep_out_row() + q] = kSolverInfinity;
  }
  return true;
}

bool StepNlp::get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) {
  for (Index i = 0; i < n; ++i) x[i] = start_[i];
  return true;
}

bool StepNlp::eval_f(Index, const Number* x, bool, Number& obj_value) {
  double total = 0.0;
  for (int k = 0; k < uav_count(); ++k) total += rows_[k].Objective(Velocity(x, k));
  for (int j = 0; j < slack_count(); ++j) total += slack_penalty_ * x[2 * uav_count() + j];
  for (int q = 0; q < keep_out_slack_count(); ++q) total += obstacle_slack_penalty_ * x[first_keep_out_slack() + q];
  obj_value = total;
  return true;
}

bool StepNlp::eval_grad_f(Index, const Number* x, bool, Number* grad_f) {
  for (int k = 0; k < uav_count(); ++k) {
    const Vec2 gradient = rows_[k].ObjectiveGradient(Velocity(x, k));
    grad_f[2 * k] = gradient.x();
    grad_f[2 * k + 1] = gradient.y();
  }
  for (int j = 0; j < slack_count(); ++j) grad_f[2 * uav_count() + j] = slack_penalty_;
  for (int q = 0; q < keep_out_slack_count(); ++q) grad_f[first_keep_out_slack() + q] = obstacle_slack_penalty_;
  return true;
}

bool StepNlp::eval_g(Index, const Number* x, bool, Index, Number* g) {
  const int K = uav_count();
  for (int k = 0; k < K; ++k) {
    const Vec2 v = Velocity(x, k);
    g[k] = rows_[k].Progress(v);
    g[K + k] = UavRows::Speed(v);
  }
  for (int r = 0; r < separation_rows(); ++r) {
    const PairConstraint& pair = RowPair(r);
    const Vec2 mu = Mu(x, pair, RowFraction(r));
    g[2 * K + r] = row_ == SeparationRow::kExact ? mu.squaredNorm() : pair.normal.dot(mu);
    if (slack_count() > 0) g[2 * K + r] += x[2 * K + r];
  }
  for (int q = 0; q < keep_out_count(); ++q) {
    const ObstacleRow& keep_out = problem_->obstacle_rows[q];
    double& row = g[first_keep_out_row() + q];
    row = problem_->tau * keep_out.normal.dot(Velocity(x, keep_out.uav));
    if (q < keep_out_slack_count()) row += x[first_keep_out_slack() + q];
  }
  return true;
}

bool StepNlp::eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) {
  const int K = uav_count();
  const double tau = problem_->tau;
  int e = 0;
  if (values == nullptr) {
    for (int k = 0; k < K; ++k)
      for (int row : {k, K + k})
        for (int axis = 0; axis < 2; ++axis) iRow[e] = row, jCol[e] = 2 * k + axis, ++e;
    for (int r = 0; r < separation_rows(); ++r) {
      const PairConstraint& pair = RowPair(r);
      for (int uav : {pair.a, pair.b})
        for (int axis = 0; axis < 2; ++axis) iRow[e] = 2 * K + r, jCol[e] = 2 * uav + axis, ++e;
    }
    for (int j = 0; j < slack_count(); ++j) iRow[e] = 2 * K + j, jCol[e] = 2 * K + j, ++e;
    for (int q = 0; q < keep_out_count(); ++q) {
      const int uav = problem_->obstacle_rows[q].uav;
      for (int axis = 0; axis < 2; ++axis) iRow[e] = first_keep_out_row() + q, jCol[e] = 2 * uav + axis, ++e;
    }
    for (int q = 0; q < keep_out_slack_count(); ++q)
      iRow[e] = first_keep_out_row() + q, jCol[e] = first_keep_out_slack() + q, ++e;
    return true;
  }
  for (int k = 0; k < K; ++k) {
    const Vec2 v = Velocity(x, k);
    const Vec2 progress = rows_[k].ProgressGradient(v);
    const Vec2 speed = UavRows::SpeedGradient(v);
    values[e++] = progress.x();
    values[e++] = progress.y();
    values[e++] = speed.x();
    values[e++] = speed.y();
  }
  for (int r = 0; r < separation_rows(); ++r) {
    const PairConstraint& pair = RowPair(r);
    const double f_tau = RowFraction(r) * tau;
    const Vec2 d = row_ == SeparationRow::kExact ? Vec2(2.0 * f_tau * Mu(x, pair, RowFraction(r)))
                                                 : Vec2(f_tau * pair.normal);
    values[e++] = d.x();
    values[e++] = d.y();
    values[e++] = -d.x();
    values[e++] = -d.y();
  }
  for (int j = 0; j < slack_count(); ++j) values[e++] = 1.0;
  for (int q = 0; q < keep_out_count(); ++q) {
    const Vec2& normal = problem_->obstacle_rows[q].normal;
    values[e++] = tau * normal.x();
    values[e++] = tau * normal.y();
  }
  for (int q = 0; q < keep_out_slack_count(); ++q) values[e++] = 1.0;
  return true;
}

bool StepNlp::eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number* lambda, bool, Index,
                     Index* iRow, Index* jCol, Number* values) {
  const int K = uav_count();
  const double tau2 = problem_->tau * problem_->tau;
  int e = 0;
  if (values == nullptr) {
    for (int i = 0; i < 2 * K; ++i) iRow[e] = i, jCol[e] = i, ++e;
    for (int r = 0; r < exact_rows(); ++r) {
      const PairConstraint& pair = RowPair(r);
      const int high = std::max(pair.a, pair.b), low = std::min(pair.a, pair.b);
      for (int axis = 0; axis < 2; ++axis) iRow[e] = 2 * high + axis, jCol[e] = 2 * low + axis, ++e;
    }
    return true;
  }
  for (int k = 0; k < K; ++k) {
    const double diagonal = rows_[k].LagrangianCurvature(obj_factor, lambda[k], lambda[K + k]);
    values[2 * k] = diagonal;
    values[2 * k + 1] = diagonal;
  }
  e = 2 * K;
  for (int r = 0; r < exact_rows(); ++r) {
    const PairConstraint& pair = RowPair(r);
    const double fraction = RowFraction(r);
    const double weight = lambda[2 * K + r] * 2.0 * fraction * fraction * tau2;
    for (int axis = 0; axis < 2; ++axis) {
      values[2 * pair.a + axis] += weight;
      values[2 * pair.b + axis] += weight;
    }
    values[e++] = -weight;
    values[e++] = -weight;
  }
  return true;
}

bool StepNlp::intermediate_callback(Ipopt::AlgorithmMode, Index, Number, Number, Number, Number, Number, Number,
                                    Number, Number, Index, const Ipopt::IpoptData*,
                                    Ipopt::IpoptCalculatedQuantities*) {
  if (std::chrono::steady_clock::now() < deadline_) return true;
  deadline_hit_ = true;
  return false;
}

void StepNlp::finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*,
                                Index, const Number*, const Number*, Number, const Ipopt::IpoptData*,
                                Ipopt::IpoptCalculatedQuantities*) {
  status_ = status;
  solution_.assign(x, x + n);
}

}  // namespace ecaso::internal
