// The step MIQCP (see bonmin_step_minlp_internal.h) and the only code that touches Bonmin.
#include "bonmin_step_minlp_internal.h"

#include "solver_lock.h"

#include <BonBonminSetup.hpp>
#include <BonCbc.hpp>
#include <BonTMINLP.hpp>
#include <BonTNLPSolver.hpp>
#include <CoinError.hpp>
#include <CoinMessageHandler.hpp>
#include <IpException.hpp>

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>

namespace ecaso::internal {
namespace {

// Bonmin and Ipopt read any bound at or beyond 1e19 as infinite.
constexpr double kInfinity = 1e20;
// Below this distance to its target a UAV's progress disc (Eq. 5) is a point: its velocity is
// fixed to zero instead of handing Ipopt a constraint with an empty interior.
constexpr double kAtTargetDistance = 1e-9;  // m
// Ipopt meets constraints only to about 1e-7 here, so each face is solved for this much more
// than it asks: the answer then holds the true face, and the objective moves by about 1e-5.
constexpr double kFaceBackoff = 1e-6;  // m
// The progress row is divided by 2 |p - T| so that it reads in metres near its boundary, like
// the distance it guards, and Ipopt's tolerance means the same thing for every UAV; below this
// distance the divisor stops shrinking.
constexpr double kProgressScaleFloor = 1e-3;  // m

}  // namespace

void StepMiqcp::Load(const StepProblem& problem, const std::vector<Disjunction>& disjunctions) {
  tau_ = problem.tau;
  midpoints_ = problem.midpoint_checks;
  uavs_.clear();
  pairs_.clear();
  faces_.clear();
  for (const PlanningUav& uav : problem.uavs) {
    const double distance = (uav.position - uav.target).norm();
    uavs_.push_back({uav.position, uav.target, uav.v_max, 1.0 / (2.0 * std::max(distance, kProgressScaleFloor))});
  }
  for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
    const PairConstraint& pair = problem.pairs[i];
    const Disjunction& disjunction = disjunctions[i];
    pairs_.push_back({pair.a, pair.b, num_faces(), static_cast<int>(disjunction.normals.size())});
    const Vec2 relative_position = uavs_[pair.a].position - uavs_[pair.b].position;
    const double closing_reach = (uavs_[pair.a].v_max + uavs_[pair.b].v_max) * tau_;
    for (const Vec2& normal : disjunction.normals) {
      // With |v| <= v_max, n . mu(f) >= n . (p_a - p_b) - |n| (v_max,a + v_max,b) f tau, so this M
      // makes the row at step fraction f vacuous at b = 0 and is the tightest such M; a face that
      // always holds needs none.
      auto least_big_m = [&](double fraction) {
        return std::max(0.0, disjunction.rhs + kFaceBackoff - normal.dot(relative_position) +
                                 normal.norm() * closing_reach * fraction);
      };
      faces_.push_back({static_cast<int>(i), normal, disjunction.rhs, least_big_m(1.0),
                        midpoints_ ? least_big_m(0.5) : 0.0});
    }
  }

  const int n = num_variables();
  const int m = num_constraints();
  variable_lower_.assign(n, 0.0);
  variable_upper_.assign(n, 1.0);
  constraint_lower_.assign(m, -kInfinity);
  constraint_upper_.assign(m, kInfinity);
  for (int k = 0; k < num_uavs(); ++k) {
    const Uav& uav = uavs_[k];
    const bool at_target = (uav.position - uav.target).norm() <= kAtTargetDistance;
    const double limit = at_target ? 0.0 : uav.v_max;
    for (int axis = 0; axis < 2; ++axis) {
      variable_lower_[2 * k + axis] = -limit;
      variable_upper_[2 * k + axis] = limit;
    }
    constraint_upper_[ProgressRow(k)] = at_target ? kInfinity : 0.0;
    constraint_upper_[SpeedRow(k)] = uav.v_max * uav.v_max;
  }
  for (int f = 0; f < num_faces(); ++f) {
    const Face& face = faces_[f];
    const Pair& pair = pairs_[face.pair];
    const Vec2 relative_position = uavs_[pair.a].position - uavs_[pair.b].position;
    const double lowest_reach =
        face.normal.dot(relative_position) + face.normal.norm() * (uavs_[pair.a].v_max + uavs_[pair.b].v_max) * tau_;
    constraint_lower_[FaceRow(f)] = face.rhs + kFaceBackoff - face.big_m - face.normal.dot(relative_position);
    // A face no velocities within the speed limits can reach is fixed off: fewer binaries to
    // branch on, same feasible set.
    if (lowest_reach < face.rhs + kFaceBackoff) variable_upper_[BinaryColumn(f)] = 0.0;
    if (midpoints_) {
      constraint_lower_[MidpointFaceRow(f)] =
          face.rhs + kFaceBackoff - face.big_m_midpoint - face.normal.dot(relative_position);
      const double lowest_reach_midpoint = face.normal.dot(relative_position) +
                                           face.normal.norm() * (uavs_[pair.a].v_max + uavs_[pair.b].v_max) * tau_ / 2.0;
      if (lowest_reach_midpoint < face.rhs + kFaceBackoff) variable_upper_[BinaryColumn(f)] = 0.0;
    }
  }
  for (int p = 0; p < num_pairs(); ++p) {
    // Exactly one face is chosen; any feasible point can pick one of the faces it satisfies,
    // and the equality gives a tighter relaxation than sum >= 1.
    constraint_lower_[CoverRow(p)] = 1.0;
    constraint_upper_[CoverRow(p)] = 1.0;
    const Pair& pair = pairs_[p];
    for (int f = pair.first_face; f < pair.first_face + pair.face_count; ++f) {
      if (faces_[f].big_m == 0.0 && faces_[f].big_m_midpoint == 0.0) {
        // This face holds for every velocity: the pair is decided before branching.
        variable_lower_[BinaryColumn(f)] = 1.0;
        break;
      }
    }
  }

  start_.assign(n, 0.0);
  std::vector<Vec2> hover(uavs_.size(), Vec2::Zero());
  SetStart(hover);
}

void StepMiqcp::SetStart(const std::vector<Vec2>& velocities) {
  for (int k = 0; k < num_uavs(); ++k) {
    for (int axis = 0; axis < 2; ++axis)
      start_[2 * k + axis] = std::clamp(velocities[k][axis], variable_lower_[2 * k + axis], variable_upper_[2 * k + axis]);
  }
  for (const Pair& pair : pairs_) {
    const Vec2 relative_position = uavs_[pair.a].position - uavs_[pair.b].position;
    const Vec2 relative_step = (velocities[pair.a] - velocities[pair.b]) * tau_;
    const Vec2 mu = relative_position + relative_step;
    const Vec2 mu_midpoint = relative_position + 0.5 * relative_step;
    // How well a face holds: at the end, and with midpoint rows at the midpoint too.
    auto margin = [&](int f) {
      const double end = faces_[f].normal.dot(mu);
      return midpoints_ ? std::min(end, faces_[f].normal.dot(mu_midpoint)) : end;
    };
    int best = -1;
    for (int f = pair.first_face; f < pair.first_face + pair.face_count; ++f) {
      start_[BinaryColumn(f)] = variable_lower_[BinaryColumn(f)];
      if (variable_lower_[BinaryColumn(f)] == 1.0) best = -2;
      const bool allowed = variable_upper_[BinaryColumn(f)] == 1.0;
      if (best != -2 && allowed && (best < 0 || margin(f) > margin(best))) best = f;
    }
    if (best >= 0) start_[BinaryColumn(best)] = 1.0;
  }
}

double StepMiqcp::Objective(const double* x) const {
  double total = 0.0;
  for (int k = 0; k < num_uavs(); ++k) {
    const Vec2 v(x[2 * k], x[2 * k + 1]);
    total += (uavs_[k].position + v * tau_ - uavs_[k].target).squaredNorm();
  }
  return total;
}

void StepMiqcp::ObjectiveGradient(const double* x, double* gradient) const {
  for (int k = 0; k < num_uavs(); ++k) {
    const Vec2 v(x[2 * k], x[2 * k + 1]);
    const Vec2 miss = uavs_[k].position + v * tau_ - uavs_[k].target;
    gradient[2 * k] = 2.0 * tau_ * miss.x();
    gradient[2 * k + 1] = 2.0 * tau_ * miss.y();
  }
  std::fill(gradient + 2 * num_uavs(), gradient + num_variables(), 0.0);
}

StepMiqcp::FaceRowTerms StepMiqcp::DecodeFaceRow(int row) const {
  const bool midpoint = row >= MidpointFaceRow(0);
  const int face = row - (midpoint ? MidpointFaceRow(0) : FaceRow(0));
  return {face, (midpoint ? 0.5 : 1.0) * tau_, midpoint ? faces_[face].big_m_midpoint : faces_[face].big_m};
}

double StepMiqcp::Constraint(int row, const double* x) const {
  const int k_count = num_uavs();
  if (row < k_count) {
    // 2 tau v.(p - T) + tau^2 |v|^2 equals |p + v tau - T|^2 - |p - T|^2 without the
    // cancellation of two large squares far from the target.
    const Vec2 v(x[2 * row], x[2 * row + 1]);
    const Uav& uav = uavs_[row];
    return uav.progress_scale * (2.0 * tau_ * v.dot(uav.position - uav.target) + tau_ * tau_ * v.squaredNorm());
  }
  if (row < 2 * k_count) {
    const int k = row - k_count;
    return x[2 * k] * x[2 * k] + x[2 * k + 1] * x[2 * k + 1];
  }
  if (row < 2 * k_count + num_face_rows()) {
    const FaceRowTerms face_row = DecodeFaceRow(row);
    const Face& face = faces_[face_row.face];
    const Pair& pair = pairs_[face.pair];
    const Vec2 relative_velocity(x[2 * pair.a] - x[2 * pair.b], x[2 * pair.a + 1] - x[2 * pair.b + 1]);
    return face_row.step * face.normal.dot(relative_velocity) - face_row.big_m * x[BinaryColumn(face_row.face)];
  }
  const Pair& pair = pairs_[row - 2 * k_count - num_face_rows()];
  double sum = 0.0;
  for (int f = pair.first_face; f < pair.first_face + pair.face_count; ++f) sum += x[BinaryColumn(f)];
  return sum;
}

void StepMiqcp::Constraints(const double* x, double* g) const {
  for (int row = 0; row < num_constraints(); ++row) g[row] = Constraint(row, x);
}

int StepMiqcp::RowGradient(int row, const double* x, int* columns, double* values) const {
  const int k_count = num_uavs();
  int count = 0;
  auto put = [&](int column, double value) {
    if (columns != nullptr) columns[count] = column;
    if (values != nullptr) values[count] = value;
    ++count;
  };
  if (row < k_count) {
    const int k = row;
    const double vx = x != nullptr ? x[2 * k] : 0.0;
    const double vy = x != nullptr ? x[2 * k + 1] : 0.0;
    const Vec2 miss = uavs_[k].position + Vec2(vx, vy) * tau_ - uavs_[k].target;
    put(2 * k, uavs_[k].progress_scale * 2.0 * tau_ * miss.x());
    put(2 * k + 1, uavs_[k].progress_scale * 2.0 * tau_ * miss.y());
  } else if (row < 2 * k_count) {
    const int k = row - k_count;
    put(2 * k, x != nullptr ? 2.0 * x[2 * k] : 0.0);
    put(2 * k + 1, x != nullptr ? 2.0 * x[2 * k + 1] : 0.0);
  } else if (row < 2 * k_count + num_face_rows()) {
    const FaceRowTerms face_row = DecodeFaceRow(row);
    const Face& face = faces_[face_row.face];
    const Pair& pair = pairs_[face.pair];
    put(2 * pair.a, face_row.step * face.normal.x());
    put(2 * pair.a + 1, face_row.step * face.normal.y());
    put(2 * pair.b, -face_row.step * face.normal.x());
    put(2 * pair.b + 1, -face_row.step * face.normal.y());
    put(BinaryColumn(face_row.face), -face_row.big_m);
  } else {
    const Pair& pair = pairs_[row - 2 * k_count - num_face_rows()];
    for (int f = pair.first_face; f < pair.first_face + pair.face_count; ++f) put(BinaryColumn(f), 1.0);
  }
  return count;
}

void StepMiqcp::JacobianStructure(int* rows, int* columns) const {
  int offset = 0;
  for (int row = 0; row < num_constraints(); ++row) {
    const int count = RowGradient(row, nullptr, columns + offset, nullptr);
    std::fill(rows + offset, rows + offset + count, row);
    offset += count;
  }
}

void StepMiqcp::JacobianValues(const double* x, double* values) const {
  int offset = 0;
  for (int row = 0; row < num_constraints(); ++row) offset += RowGradient(row, x, nullptr, values + offset);
}

void StepMiqcp::HessianStructure(int* rows, int* columns) const {
  for (int i = 0; i < 2 * num_uavs(); ++i) {
    rows[i] = i;
    columns[i] = i;
  }
}

void StepMiqcp::HessianValues(double objective_factor, const double* multipliers, double* values) const {
  const double tau_squared = tau_ * tau_;
  for (int k = 0; k < num_uavs(); ++k) {
    const double progress = multipliers != nullptr ? multipliers[ProgressRow(k)] : 0.0;
    const double speed = multipliers != nullptr ? multipliers[SpeedRow(k)] : 0.0;
    const double diagonal = 2.0 * tau_squared * (objective_factor + uavs_[k].progress_scale * progress) + 2.0 * speed;
    values[2 * k] = diagonal;
    values[2 * k + 1] = diagonal;
  }
}

void StepMiqcp::ExtractVelocities(const double* x, std::vector<Vec2>& velocities) const {
  velocities.resize(uavs_.size());
  for (int k = 0; k < num_uavs(); ++k) velocities[k] = Vec2(x[2 * k], x[2 * k + 1]);
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Forwards every query to a StepMiqcp; owns nothing.
class StepTminlp final : public Bonmin::TMINLP {
 public:
  explicit StepTminlp(const StepMiqcp& miqcp) : miqcp_(miqcp) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    Ipopt::TNLP::IndexStyleEnum& index_style) override {
    n = miqcp_.num_variables();
    m = miqcp_.num_constraints();
    nnz_jac_g = miqcp_.num_jacobian_nonzeros();
    nnz_h_lag = miqcp_.num_hessian_nonzeros();
    index_style = Ipopt::TNLP::C_STYLE;
    return true;
  }

  bool get_variables_types(Index n, VariableType* var_types) override {
    for (Index i = 0; i < n; ++i) var_types[i] = miqcp_.IsBinary(i) ? BINARY : CONTINUOUS;
    return true;
  }

  bool get_variables_linearity(Index n, Ipopt::TNLP::LinearityType* var_types) override {
    for (Index i = 0; i < n; ++i)
      var_types[i] = miqcp_.IsBinary(i) ? Ipopt::TNLP::LINEAR : Ipopt::TNLP::NON_LINEAR;
    return true;
  }

  bool get_constraints_linearity(Index m, Ipopt::TNLP::LinearityType* const_types) override {
    for (Index row = 0; row < m; ++row)
      const_types[row] = miqcp_.IsLinearConstraint(row) ? Ipopt::TNLP::LINEAR : Ipopt::TNLP::NON_LINEAR;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    std::copy_n(miqcp_.variable_lower().data(), n, x_l);
    std::copy_n(miqcp_.variable_upper().data(), n, x_u);
    std::copy_n(miqcp_.constraint_lower().data(), m, g_l);
    std::copy_n(miqcp_.constraint_upper().data(), m, g_u);
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U, Index m,
                          bool init_lambda, Number* lambda) override {
    if (init_x) std::copy_n(miqcp_.start().data(), n, x);
    if (init_z) {
      std::fill_n(z_L, n, 0.0);
      std::fill_n(z_U, n, 0.0);
    }
    if (init_lambda) std::fill_n(lambda, m, 0.0);
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& obj_value) override {
    obj_value = miqcp_.Objective(x);
    return true;
  }

  bool eval_grad_f(Index, const Number* x, bool, Number* grad_f) override {
    miqcp_.ObjectiveGradient(x, grad_f);
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    miqcp_.Constraints(x, g);
    return true;
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      miqcp_.JacobianStructure(iRow, jCol);
    } else {
      miqcp_.JacobianValues(x, values);
    }
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number* lambda, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      miqcp_.HessianStructure(iRow, jCol);
    } else {
      miqcp_.HessianValues(obj_factor, lambda, values);
    }
    return true;
  }

  bool eval_gi(Index, const Number* x, bool, Index i, Number& gi) override {
    gi = miqcp_.Constraint(i, x);
    return true;
  }

  bool eval_grad_gi(Index, const Number* x, bool, Index i, Index& nele_grad_gi, Index* jCol,
                    Number* values) override {
    nele_grad_gi = miqcp_.RowGradient(i, values != nullptr ? x : nullptr, jCol, values);
    return true;
  }

  // The answer is read from Bonmin::Bab, which keeps the best solution itself.
  void finalize_solution(TMINLP::SolverReturn, Index, const Number*, Number) override {}

  const BranchingInfo* branchingInfo() const override { return nullptr; }
  // No SOS1 sets over the faces: with binaries fixed by bounds they trip an assertion in
  // OsiSimpleInteger::createBranch (Debian builds Osi with asserts on), which aborts.
  const SosInfo* sosConstraints() const override { return nullptr; }

 private:
  const StepMiqcp& miqcp_;
};

// Bonmin and Cbc write some messages to their handler whatever the log levels say (strong
// branching's "Very small infeasibility", for one); the engine does no I/O, so drop them all.
class SilentMessageHandler final : public CoinMessageHandler {
 public:
  int print() override { return 0; }
  CoinMessageHandler* clone() const override { return new SilentMessageHandler(*this); }
};

// Bonmin installs its own SIGINT handler on every branch-and-bound and never removes it; put
// the host's back so Ctrl-C and graceful shutdown keep working after a solve.
class SigintHandlerKeeper {
 public:
  SigintHandlerKeeper() { saved_ = sigaction(SIGINT, nullptr, &previous_) == 0; }
  ~SigintHandlerKeeper() {
    if (saved_) sigaction(SIGINT, &previous_, nullptr);
  }
  SigintHandlerKeeper(const SigintHandlerKeeper&) = delete;
  SigintHandlerKeeper& operator=(const SigintHandlerKeeper&) = delete;

 private:
  struct sigaction previous_ {};
  bool saved_ = false;
};

void SetOptions(Bonmin::BonminSetup& setup, const BonminRunSettings& settings) {
  Ipopt::SmartPtr<Ipopt::OptionsList> options = setup.options();
  options->SetStringValue("bonmin.algorithm",
                          settings.algorithm == BonminAlgorithm::kOuterApproximation ? "B-OA" : "B-BB");
  options->SetIntegerValue("bonmin.node_limit", std::max(1, settings.node_limit));
  // Cumulative over the tree, so it tracks the work a step does (an iteration's cost grows with
  // the step's size, a node's count alone does not) and, unlike the clock, is reproducible.
  if (settings.iteration_limit > 0) options->SetIntegerValue("bonmin.iteration_limit", settings.iteration_limit);
  options->SetNumericValue("bonmin.time_limit", std::max(1e-3, settings.time_limit_seconds));
  if (settings.cutoff) options->SetNumericValue("bonmin.cutoff", *settings.cutoff);
  // The planner hands in a feasible incumbent as the cutoff, so primal heuristics only cost
  // time; the feasibility pump alone ran 200 NLPs at the root of a 28-pair step, past any
  // time limit, since Cbc checks the clock only between nodes.
  for (const char* heuristic :
       {"bonmin.heuristic_feasibility_pump", "bonmin.heuristic_dive_fractional", "bonmin.heuristic_dive_vectorLength",
        "bonmin.heuristic_dive_MIP_fractional", "bonmin.heuristic_dive_MIP_vectorLength", "bonmin.heuristic_RINS",
        "bonmin.heuristic_local_branching", "bonmin.fix_and_solve_heuristic", "bonmin.dummy_pump_heuristic",
        "bonmin.pump_for_minlp"})
    options->SetStringValue(heuristic, "no");
  // One NLP per node: strong branching spends up to 2 x 20 NLPs per node, so the node limit
  // would no longer track the work done, and it proved optimality no faster here.
  options->SetStringValue("bonmin.variable_selection", "most-fractional");
  // Fixed seed: any random restart Bonmin might make is reproducible.
  options->SetIntegerValue("bonmin.random_generator_seed", 1);
  options->SetIntegerValue("max_iter", std::max(1, settings.max_iterations));
  // MUMPS' default workspace (ten times its estimate) costs more in page faults than these
  // tiny factorisations take; Ipopt grows it again if MUMPS ever asks.
  options->SetIntegerValue("mumps_mem_percent", 5);
  options->SetStringValue("sb", "yes");
  options->SetIntegerValue("print_level", 0);
  for (const char* log_option : {"bonmin.bb_log_level", "bonmin.nlp_log_level", "bonmin.lp_log_level",
                                 "bonmin.milp_log_level", "bonmin.oa_log_level", "bonmin.oa_cuts_log_level",
                                 "bonmin.fp_log_level", "bonmin.nlp_log_at_root"})
    options->SetIntegerValue(log_option, 0);
}

BonminResult RunLocked(const StepMiqcp& miqcp, const BonminRunSettings& settings) {
  BonminResult result;
  result.bound = -std::numeric_limits<double>::infinity();
  SigintHandlerKeeper sigint_keeper;
  Ipopt::SmartPtr<Bonmin::TMINLP> tminlp = new StepTminlp(miqcp);
  const SilentMessageHandler silent;
  Bonmin::BonminSetup setup(&silent);
  setup.initializeOptionsAndJournalist();
  // An empty option string marks the options as read, so initialize() below never opens a
  // bonmin.opt in the working directory; the Ipopt side is initialised with "" and reads no
  // ipopt.opt either. Everything is then set in code.
  setup.readOptionsString("");
  SetOptions(setup, settings);
  setup.initialize(tminlp);

  Bonmin::Bab bab;
  // Cbc checks its time limit against the wall clock, not CPU time, so the guard means the
  // same on a loaded machine.
  bab.model().setUseElapsedTime(true);
  bab(setup);

  result.nodes = bab.numNodes();
  result.iterations = bab.iterationCount();
  const int cbc_status = bab.model().status();
  const bool has_solution = bab.bestSolution() != nullptr;
  if (has_solution) {
    result.x.assign(bab.bestSolution(), bab.bestSolution() + miqcp.num_variables());
    result.objective = miqcp.Objective(result.x.data());
  }
  const double bound = bab.bestBound();
  if (std::isfinite(bound) && std::abs(bound) < 1e100) result.bound = bound;

  switch (bab.mipStatus()) {
    case Bonmin::Bab::FeasibleOptimal:
      // Bab leaves this status untouched when Cbc reports numerical difficulties (status 2).
      result.outcome = (has_solution && cbc_status == 0) ? BonminOutcome::kProvenOptimal : BonminOutcome::kError;
      if (result.outcome == BonminOutcome::kProvenOptimal) result.bound = std::min(result.bound, result.objective);
      break;
    case Bonmin::Bab::ProvenInfeasible:
      result.outcome = BonminOutcome::kNothingBelowCutoff;
      break;
    case Bonmin::Bab::Feasible:
      result.outcome = has_solution ? BonminOutcome::kLimitWithSolution : BonminOutcome::kLimitWithoutSolution;
      break;
    case Bonmin::Bab::NoSolutionKnown:
      result.outcome = BonminOutcome::kLimitWithoutSolution;
      break;
    default:
      result.outcome = BonminOutcome::kError;
      break;
  }
  if (result.outcome == BonminOutcome::kError) {
    result.x.clear();
    result.error = "Bonmin stopped with Cbc status " + std::to_string(cbc_status);
  }
  const bool stopped_by_limit =
      result.outcome == BonminOutcome::kLimitWithSolution || result.outcome == BonminOutcome::kLimitWithoutSolution;
  const bool iterations_spent = settings.iteration_limit > 0 && result.iterations >= settings.iteration_limit;
  result.time_limit_hit = stopped_by_limit && result.nodes < settings.node_limit && !iterations_spent;
  return result;
}

}  // namespace

BonminResult SolveWithBonmin(const StepMiqcp& miqcp, const BonminRunSettings& settings) {
  std::lock_guard<std::mutex> lock(SolverMutex());
  BonminResult failure;
  failure.outcome = BonminOutcome::kError;
  failure.bound = -std::numeric_limits<double>::infinity();
  try {
    return RunLocked(miqcp, settings);
  } catch (Bonmin::TNLPSolver::UnsolvedError* error) {
    // Bonmin throws this one by pointer and leaves it to the catcher.
    failure.error = "Bonmin: unsolved NLP (" + (error != nullptr ? error->errorName() : std::string("?")) + ")";
    delete error;
  } catch (const CoinError& error) {
    failure.error = "Bonmin: " + error.className() + "::" + error.methodName() + ": " + error.message();
  } catch (const Ipopt::IpoptException& error) {
    failure.error = "Ipopt: " + error.Message();
  } catch (const std::exception& error) {
    failure.error = std::string("Bonmin: ") + error.what();
  } catch (...) {
    failure.error = "Bonmin: unknown exception";
  }
  return failure;
}

}  // namespace ecaso::internal
