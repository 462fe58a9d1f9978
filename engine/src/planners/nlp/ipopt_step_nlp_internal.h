// Ipopt adapter for one planning step. Only this file and its .cpp see Ipopt's types. The
// objective, progress and speed rows come from the shared step model (step_rows.h, with
// ProgressScaling::kSquared); only the separation rows are written here.
//
// Variables: x = [v_0x, v_0y, ..., v_(K-1)y, s_0 ... s_(P-1), o_0 ... o_(Q-1)] (slacks only in
// slack mode: s per pair, o per keep-out row), m/s, m.
// Constraints, in order: K progress rows (Eq. 5), K speed rows (Eq. 7), P separation rows at
// t + tau, then (with StepProblem::midpoint_checks, no slack) P more at t + tau/2, then Q keep-out
// rows tau n . v (+ o) >= offset - n . p (StepProblem::obstacle_rows; their faces are ignored:
// the row alone is a valid, conservative constraint, and linear, so it holds over the whole step).
// A separation row is either exact, |mu|^2 >= R^2 (non-convex), or a half-plane n . mu (+ s) >= R.
#pragma once

#include "ecaso/planner.h"
#include "step/step_rows.h"

#include <IpTNLP.hpp>

#include <chrono>
#include <vector>

namespace ecaso::internal {

enum class SeparationRow { kExact, kHalfPlane };

class StepNlp final : public Ipopt::TNLP {
 public:
  /// Re-targets the adapter at a new problem without reallocating when sizes allow.
  /// slack_penalty > 0 adds one slack per pair (half-plane rows only), costing penalty * s, and
  /// one per keep-out row, costing obstacle_slack_penalty * o.
  void Configure(const StepProblem* problem, SeparationRow row, double slack_penalty,
                 const std::vector<Vec2>& start, double obstacle_slack_penalty = 0.0);

  /// Ipopt stops (USER_REQUESTED_STOP) at the first iteration that ends past this instant:
  /// its own max_cpu_time measures CPU time, which under load runs slower than the wall clock.
  void SetDeadline(std::chrono::steady_clock::time_point deadline) { deadline_ = deadline; }
  bool deadline_hit() const { return deadline_hit_; }

  const std::vector<double>& solution() const { return solution_; }
  Ipopt::SolverReturn solver_status() const { return status_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                          Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Index nele_jac,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index m,
              const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda, Ipopt::Number obj_value,
                         const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu, Ipopt::Number d_norm,
                             Ipopt::Number regularization_size, Ipopt::Number alpha_du, Ipopt::Number alpha_pr,
                             Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

 private:
  int uav_count() const { return static_cast<int>(problem_->uavs.size()); }
  int pair_count() const { return static_cast<int>(problem_->pairs.size()); }
  int keep_out_count() const { return static_cast<int>(problem_->obstacle_rows.size()); }
  int slack_count() const { return slack_penalty_ > 0.0 ? pair_count() : 0; }
  int keep_out_slack_count() const { return slack_penalty_ > 0.0 ? keep_out_count() : 0; }
  /// The first keep-out row, and the first keep-out slack column.
  int first_keep_out_row() const { return 2 * uav_count() + separation_rows(); }
  int first_keep_out_slack() const { return 2 * uav_count() + slack_count(); }
  /// Separation rows: every pair at the step's end, then (with midpoint checks) at its middle.
  int separation_rows() const { return with_midpoints() ? 2 * pair_count() : pair_count(); }
  bool with_midpoints() const { return problem_->midpoint_checks && slack_count() == 0; }
  int exact_rows() const { return row_ == SeparationRow::kExact ? separation_rows() : 0; }
  const PairConstraint& RowPair(int row) const { return problem_->pairs[row % pair_count()]; }
  double RowFraction(int row) const { return row < pair_count() ? 1.0 : 0.5; }
  Vec2 Velocity(const Ipopt::Number* x, int k) const { return {x[2 * k], x[2 * k + 1]}; }
  Vec2 Mu(const Ipopt::Number* x, const PairConstraint& pair, double fraction) const;

  const StepProblem* problem_ = nullptr;
  std::vector<UavRows> rows_;  // one per UAV, rebuilt by Configure
  SeparationRow row_ = SeparationRow::kHalfPlane;
  double slack_penalty_ = 0.0;
  double obstacle_slack_penalty_ = 0.0;
  std::vector<double> start_;
  std::vector<double> solution_;
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  std::chrono::steady_clock::time_point deadline_ = std::chrono::steady_clock::time_point::max();
  bool deadline_hit_ = false;
};

}  // namespace ecaso::internal
