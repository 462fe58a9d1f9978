// The "qp" method: the convex half-plane form as an exact QP, then sequential convex
// re-linearisation (docs/method.md, "qp").
//
// Objective, in v (m/s): sum 1/2 |v - v_straight|^2, the least change from each UAV's
// straight-line velocity (GreedyVelocity). The paper's sum |p + v tau - T|^2 is, far from the
// targets, a linear reward for progress: it turns a UAV at full speed rather than slowing it, and
// every turn is path length. Measured over 94 missions (docs/method.md, "qp"), the velocity
// change detours 3 to 10 times less at the same separation. The speed disc |v| <= v_max and the
// progress disc |v - g| <= |g| (Eq. 5, g = (T - p) / tau) become regular polygons inscribed in
// them, so every point the QP returns satisfies (5) and (7) exactly; the straight-line velocity
// and hover are vertices, so they stay feasible.
//
// Separation rows (scaled by 1/h, m/s), d = p_a - p_b:
//   a pair outside its circle (|d| >= R): one normal n with n . d >= R and
//       n . (v_a - v_b) >= (R - n . d) / h,  i.e. n . (d + (v_a - v_b) h) >= R,
//     so by linearity the means' whole chord over [0, h] stays in the half-plane n . x >= R:
//     no instant of the step comes closer than R, and with h > tau (planner.look_ahead) the pair
//     also turns early for a meeting up to h ahead, as ORCA's time horizon does;
//   a pair inside it: the end and midpoint rows n . mu(1) >= R, m . mu(1/2) >= R, and
//     d . (v_a - v_b) >= 0, under which its means never close within the step.
// The first solve uses the pair's (roundabout-turned) normal, turned into the arc n . d >= R; each
// later solve re-linearises at the last answer, on the normal of the arc nearest to the direction
// of d + (v_a - v_b) h. The last answer satisfies the new rows, so the objective never rises.
#include "solvers/dual_active_set_qp.h"
#include "solvers/working_set_qp.h"
#include "step/planners_internal.h"
#include "step/step_decomposition.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace ecaso::internal {
namespace {

// Faces of the inscribed polygons: speed is lost by at most 1 - cos(pi/64) = 0.12 % off a vertex
// (docs/tuning.md).
constexpr int kSpeedFaces = 64;
constexpr int kProgressFaces = 64;  // even, so that v = 2 g is a vertex opposite v = 0
static_assert(kSpeedFaces == kProgressFaces, "both polygons share one table of face normals");

// Unit normals of the faces of a regular kSpeedFaces-gon with a vertex at angle 0: face j's is
// at pi (2 j + 1) / kSpeedFaces. Each UAV's polygons are this one rotated to its heading, so a
// step's polygons cost no trigonometry (they were 40 % of a median random-256 step).
const std::array<Vec2, kSpeedFaces> kFaceNormals = [] {
  std::array<Vec2, kSpeedFaces> normals;
  for (int j = 0; j < kSpeedFaces; ++j) {
    const double angle = M_PI * (2 * j + 1) / kSpeedFaces;
    normals[static_cast<std::size_t>(j)] = Vec2(std::cos(angle), std::sin(angle));
  }
  return normals;
}();

// `vector` turned by the angle of the unit vector `by`.
Vec2 Rotated(const Vec2& vector, const Vec2& by) {
  return Vec2(by.x() * vector.x() - by.y() * vector.y(), by.y() * vector.x() + by.x() * vector.y());
}

// Of the unit vectors n with n . d >= needed (d: a 2-vector with |d| >= needed - a little; the
// arc of half-angle acos(needed / |d|) about d, a single direction when |d| <= needed), the one
// nearest in angle to `direction` (any 2-vector; zero counts as angle 0). Square roots only: the
// re-linearisations call it for every pair.
Vec2 NearestWithinArc(const Vec2& d, double needed, const Vec2& direction) {
  const Vec2 axis = d / d.norm();
  const Vec2 wanted = direction.norm() > 0.0 ? Vec2(direction / direction.norm()) : Vec2(1.0, 0.0);
  const double cos_arc = std::min(1.0, needed / d.norm());
  if (axis.dot(wanted) >= cos_arc) return wanted;
  const double sin_arc = std::sqrt(std::max(0.0, 1.0 - cos_arc * cos_arc));
  const double side = axis.x() * wanted.y() - axis.y() * wanted.x() >= 0.0 ? 1.0 : -1.0;
  return cos_arc * axis + side * sin_arc * Vec2(-axis.y(), axis.x());
}
// Separation is asked with this much to spare, so the exact check below passes cleanly, m.
constexpr double kSeparationBackoff = 1e-9;
// A pair this close to exactly R apart (typically where last step's row left it) counts as on
// the circle: its chord is kept in the half-plane of its own direction, m.
constexpr double kOnTheCircle = 1e-2;
// A pair held where it is (HoldInsidePairsWhereTheyAre) is asked for its distance less this, so
// that hover keeps its rows with the backoff above to spare, m.
constexpr double kStayWhereItIs = 1e-8;
// Only pairs inside their circle by less than this are held where they are, m: pairs deeper inside
// part as the stage without the no-closing rows lets them (docs/tuning.md).
constexpr double kNearTheCircle = 0.1;
// Re-linearisations after the first solve; they stop earlier once the objective improves by less
// than kScpRelativeStall of itself.
constexpr int kMaxScpIterations = 10;
constexpr double kScpRelativeStall = 1e-4;
// Accepting an answer: the same exact check, and tolerance, as the Ipopt planners.
constexpr double kFeasibilityTolerance = 1e-6;
// A UAV this close to its target has a progress disc of radius ~0: it hovers (v = 0 is its
// only admissible velocity), m.
constexpr double kAtTarget = 1e-9;
// Slack fallback: cost per m/s of a separation row's shortfall (the Ipopt fallback's 1e4 per m,
// in this scaling), plus 1/2 s^2 that keeps the QP strictly convex.
constexpr double kSlackCostPerTau = 5e3;
// Constraint generation drops a working pair whose rows all hold by more than this (m, and m^2/s
// for the no-closing row): far above the solver's tolerance, so its multiplier is surely zero.
constexpr double kPruningRoom = 1e-6;
// Rounds of one convex solve that may drop pairs; after them the working set only grows.
constexpr int kPruningRounds = 20;
// Components of at least this many columns (64 UAVs) are first re-solved from the rows that were
// active when they were last solved (SolveLargeOrDense); below it the dense dual method is fast.
constexpr int kWorkingSetColumns = 128;
// Slack fallback size guard: past this many columns the dense method's two n x n factors of a
// slack problem would pass 256 MiB, and the component hovers.
constexpr int kMaxDenseSlackColumns = 4096;
// Row changes of WorkingSetQp after its hot start, per column, before the dense method takes
// over: a change costs it a sparse solve, the dense method O(n^2) a row (docs/tuning.md).
constexpr int kWorkingSetChangesPerColumn = 2;

class QpPlanner final : public GuidedStepPlanner {
 public:
  QpPlanner(const PlannerSettings& settings, bool relinearise) : settings_(settings), relinearise_(relinearise) {}

  StepSolution SolveGuided(const StepProblem& problem, const StepGuidance& guidance, const SolveBudget& budget) override {
    guidance_ = &guidance;
    const SteadyClock::time_point deadline = DeadlineFrom(budget);
    StepSolution solution;
    solution.velocities = GreedyOf(problem, guidance, solution.velocities);
    if (problem.pairs.empty() && problem.obstacle_rows.empty()) {
      solution.objective = StepObjective(problem, solution.velocities);
      return solution;
    }
    PrepareCluster(problem);
    const ChainAnswer answer = RunFallbackChain(problem, deadline, solution.iterations);
    if (!answer.answered) {
      if (answer.status == QpStatus::kDeadline) return HoverWithWork(problem, solution.iterations);
      return SlackFallback(problem, deadline, solution.iterations);
    }
    solution.velocities = current_;
    solution.objective = StepObjective(problem, solution.velocities);
    solution.status = SolveStatus::kOptimal;
    solution.detail = Detail(answer.status, answer.stage);
    answer_stage_ = answer.stage;
    if (relinearise_) Relinearise(problem, *answer.planned, deadline, solution);
    return solution;
  }

  /// The stages of the fallback chain, in the order tried. Each changes the rows of the one
  /// before; the first whose QP answers within the exact check is the step's plan.
  enum class Stage {
    kLookAheadRows,         ///< every row, pairs outside their circle looking planner.look_ahead ahead
    kStepHorizon,           ///< the same rows looking one step ahead
    kWithoutNoClosingRows,  ///< as before the no-closing rows, if that closes no pair near its circle
    kInsidePairsHeld,       ///< pairs near their circle asked only to stay where they are
    kSlack,                 ///< every row with a penalised slack: always feasible, may fall short
    kHover,                 ///< no time left, or too large for the slack method
  };
  static const char* StageName(Stage stage) {
    switch (stage) {
      case Stage::kLookAheadRows: return "look-ahead rows";
      case Stage::kStepHorizon: return "step horizon";
      case Stage::kWithoutNoClosingRows: return "without no-closing rows";
      case Stage::kInsidePairsHeld: return "inside pairs held";
      case Stage::kSlack: return "slack";
      case Stage::kHover: return "hover";
    }
    return "?";
  }

 private:
  struct ChainAnswer {
    bool answered = false;
    QpStatus status = QpStatus::kOptimal;  // of the last stage tried
    Stage stage = Stage::kLookAheadRows;   // the last stage tried
    const StepProblem* planned = nullptr;  // the rows actually planned: the step's, or kept_problem_
  };

  // The workspace for one cluster: polygons, incidence, normals, and the working problem, which
  // differs from the step's only in its pairs (ConvexSolve sets them). Every problem the cluster's
  // stages plan (the step's, or kept_problem_) has its UAVs and pairs, so guidance_ indexes all.
  void PrepareCluster(const StepProblem& problem) {
    // qp only: the half-plane form (miqp's warm start) stays as it was.
    no_closing_rows_ = relinearise_ && settings_.rules.no_closing_rows;
    BuildPolygons(problem);
    BuildIncidence(problem);
    ResetNormals(problem);
    // The working-set hints serve this cluster's own re-solves only, so that a cluster's answer
    // does not depend on the clusters solved before it.
    polygon_row_active_.clear();
    pair_row_active_.assign(kRowKindsPerPair * problem.pairs.size(), 0);
    working_problem_.tau = problem.tau;
    working_problem_.midpoint_checks = problem.midpoint_checks;
    working_problem_.uavs = problem.uavs;
  }

  // Tries the stages kLookAheadRows to kInsidePairsHeld in turn, each only while no earlier one
  // answered and the clock has not run out. Leaves no_closing_rows_ as the last stage set it,
  // which the slack stage keeps.
  ChainAnswer RunFallbackChain(const StepProblem& problem, SteadyClock::time_point deadline, int& iterations) {
    ChainAnswer answer;
    answer.planned = &problem;
    auto attempt = [&](Stage stage, const StepProblem& rows) {
      answer.stage = stage;
      answer.planned = &rows;
      working_.assign(problem.pairs.size(), 0);
      answer.status = ConvexSolve(rows, false, deadline, iterations);
      answer.answered = answer.status == QpStatus::kOptimal && Accept(rows, current_);
    };
    auto go_on = [&] { return !answer.answered && answer.status != QpStatus::kDeadline; };
    attempt(Stage::kLookAheadRows, problem);
    if (go_on() && std::any_of(horizons_.begin(), horizons_.end(), [&](double h) { return h > problem.tau; })) {
      std::fill(horizons_.begin(), horizons_.end(), problem.tau);
      attempt(Stage::kStepHorizon, problem);
    }
    if (!no_closing_rows_ || !go_on()) return answer;
    // The no-closing rows shrink the feasible set; where the crowd then has no answer, the step is
    // planned as before they existed rather than by the slack fallback, as long as that answer
    // closes no pair inside its circle all the same.
    no_closing_rows_ = false;
    attempt(Stage::kWithoutNoClosingRows, problem);
    if (answer.status == QpStatus::kDeadline || (answer.answered && InsidePairsKeepTheirDistance(problem, current_)) ||
        !HoldInsidePairsWhereTheyAre(problem, kept_problem_))
      return answer;
    no_closing_rows_ = true;
    ResetNormals(kept_problem_);
    std::fill(horizons_.begin(), horizons_.end(), problem.tau);
    attempt(Stage::kInsidePairsHeld, kept_problem_);
    return answer;
  }

  // Sequential convex programming from the accepted answer: each round re-linearises every pair
  // at the last answer and keeps the new one only while it stays acceptable and lowers the
  // velocity change.
  void Relinearise(const StepProblem& problem, const StepProblem& planned, SteadyClock::time_point deadline,
                   StepSolution& solution) {
    double accepted = VelocityChange(problem, solution.velocities);
    relinearised_at_.clear();
    for (int iteration = 0; iteration < kMaxScpIterations; ++iteration) {
      RelineariseAt(planned, solution.velocities);
      const QpStatus status = ConvexSolve(planned, false, deadline, solution.iterations, true);
      if (status == QpStatus::kDeadline) {
        solution.status = SolveStatus::kBudgetReached;
        solution.detail = Detail(status, answer_stage_);
        solution.wall_clock_hit = true;
        break;
      }
      if (status != QpStatus::kOptimal || !AcceptChange(planned, solution.velocities, current_)) break;
      if (!no_closing_rows_ && !InsidePairsKeepTheirDistance(problem, current_)) break;
      const double objective = VelocityChange(problem, current_);
      if (!(objective < accepted)) break;
      const double improvement = accepted - objective;
      accepted = objective;
      solution.velocities = current_;
      solution.objective = StepObjective(problem, current_);
      if (improvement <= kScpRelativeStall * objective) break;
    }
  }

  // Midpoint and end rows alone would let the chord between them dip to sqrt(R^2 - (L/4)^2), L the
  // closing distance (random-64 seed 10: 3.22 m by estimate, 0.96 m true, R = 3.74 m), so every
  // pair that can (on or outside its circle, up to kOnTheCircle of the estimate's drift) keeps
  // its whole chord in one half-plane.
  static bool KeepsChordInHalfPlane(const PairConstraint& pair, double separation) {
    return separation >= pair.required - kOnTheCircle;
  }

  // A pair that starts the step on or inside its circle: the midpoint and end rows alone let it
  // slide past the other UAV, meeting R at t + tau/2 and t + tau but passing sqrt(R^2 - (L/4)^2)
  // apart in between (random-256 seed 10: 2.86 m by estimate, 0.86 m true, R = 3.74 m). It also
  // gets the row d . (v_a - v_b) >= 0: |d + s (v_a - v_b) tau|^2 = |d|^2 + 2 s tau d . (v_a - v_b)
  // + s^2 |..|^2, so the means then never come closer than where they started, at any instant.
  // Pair i of the cluster.
  bool HoldsInside(const StepProblem& problem, const PairConstraint& pair, std::size_t i) const {
    if (!no_closing_rows_ || guidance_->MovesAsOne(i)) return false;
    const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
    return d.norm() < pair.required + kOnTheCircle && d.norm() > 0.0;
  }

  // random-512 seed 8287663969196408 (eps 1e-5, `filter`), step 72: B hovers at its pad, on A's
  // straight line, and new fixes put A 2 cm inside the pair's circle. Eq. 5 lets neither move
  // away, so the rows that get the pair out to R and forbid closing have no answer, and without
  // the no-closing rows A slid past B (0.71 m true). So where that answer closes a pair near its
  // circle (NearTheCircle), each such pair is asked only to stay where it is: its required
  // distance becomes its distance now, which makes its rows d . (v_a - v_b) >= 0, and hover meets
  // them. The pair gets out in a later step (by the stall rule if need be); the controller's own
  // report keeps the true requirement. Writes `kept` and returns whether any pair was near.
  bool HoldInsidePairsWhereTheyAre(const StepProblem& problem, StepProblem& kept) const {
    kept = problem;
    bool any = false;
    for (std::size_t i = 0; i < kept.pairs.size(); ++i) {
      PairConstraint& pair = kept.pairs[i];
      const double distance = (problem.uavs[pair.a].position - problem.uavs[pair.b].position).norm();
      if (guidance_->MovesAsOne(i) || !NearTheCircle(pair, distance)) continue;
      pair.required = distance - kStayWhereItIs;
      any = true;
    }
    return any;
  }

  // Inside its circle by less than kNearTheCircle: a pair that left the circle only through the
  // estimates' jitter from one step to the next.
  static bool NearTheCircle(const PairConstraint& pair, double distance) {
    return distance < pair.required && distance >= pair.required - kNearTheCircle;
  }

  // Whether every pair near its circle (NearTheCircle) keeps d . (v_a - v_b) >= 0, the no-closing
  // row, within the acceptance tolerance: then its means never come closer than they start.
  bool InsidePairsKeepTheirDistance(const StepProblem& problem, const std::vector<Vec2>& velocities) const {
    for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
      const PairConstraint& pair = problem.pairs[i];
      const double distance = (problem.uavs[pair.a].position - problem.uavs[pair.b].position).norm();
      if (guidance_->MovesAsOne(i) || !NearTheCircle(pair, distance)) continue;
      if (Closing(problem, pair, velocities) > kFeasibilityTolerance) return false;
    }
    return true;
  }

  // The no-closing row d/|d| . (v_a - v_b) (+ s) >= 0: PairRow's row with the shortfall term
  // cancelled. False for d = 0 (no direction) or a pair with no column here.
  bool NoClosingRow(const StepProblem& problem, const PairConstraint& pair, int slack_column, QpRow& row) const {
    const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
    if (!(d.norm() > 0.0) || !PairRow(problem, pair, d / d.norm(), problem.tau, slack_column, row)) return false;
    row.rhs = 0.0;
    return true;
  }

  // How far ahead a pair's row looks, s: the step's look-ahead (StepGuidance::look_ahead, else
  // planner.look_ahead) for a pair outside its circle, but never past the sooner of the two
  // arrivals (a UAV stops there, so its straight line ends), and never less than the step. Any
  // h >= tau keeps the step's own chord in the half-plane.
  double HorizonOf(const StepProblem& problem, const PairConstraint& pair, double separation) const {
    const double horizon = guidance_->look_ahead > 0.0 ? guidance_->look_ahead : settings_.look_ahead;
    if (!relinearise_ || horizon <= problem.tau || separation < pair.required + kOnTheCircle) return problem.tau;
    const PlanningUav& a = problem.uavs[pair.a];
    const PlanningUav& b = problem.uavs[pair.b];
    const double arrival = std::min((a.target - a.position).norm() / a.v_max, (b.target - b.position).norm() / b.v_max);
    return std::clamp(arrival, problem.tau, horizon);
  }

  // d + (v_a - v_b) h for the pair's look-ahead h, m.
  Vec2 AheadMean(const StepProblem& problem, std::size_t i, const std::vector<Vec2>& velocities) const {
    const PairConstraint& pair = problem.pairs[i];
    return problem.uavs[pair.a].position - problem.uavs[pair.b].position +
           (velocities[pair.a] - velocities[pair.b]) * horizons_[i];
  }

  // The pairs' own (roundabout-turned) normals; for qp, each turned back towards d just as far as
  // needed for n . d >= R, so the whole chord stays in the half-plane (see Relinearise). miqp's
  // warm start keeps the pair's normal: it is face 0.
  void ResetNormals(const StepProblem& problem) {
    horizons_.clear();
    end_normals_.clear();
    for (const PairConstraint& pair : problem.pairs) {
      Vec2 normal = pair.normal;
      const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
      const double separation = d.norm();
      const double needed = pair.required + kSeparationBackoff;
      if (relinearise_ && KeepsChordInHalfPlane(pair, separation) && normal.dot(d) < needed) {
        normal = NearestWithinArc(d, needed, normal);
      }
      end_normals_.push_back(normal);
      horizons_.push_back(HorizonOf(problem, pair, separation));
    }
    mid_normals_ = end_normals_;
  }

  // The convex program for the current normals, by constraint generation: only pairs whose
  // rows the current velocities violate enter ("working" pairs, which then stay); the working
  // pairs split the cluster into smaller components, each solved exactly on its own, and the
  // rest keep their greedy velocities. When no pair is violated the answer solves the relaxed
  // program and satisfies every row, so it is the optimum of the whole (convexity).
  //
  // After a re-linearisation (from_last_answer), current_ is still the last answer: a component
  // none of whose working pairs changed normal has the same rows as when it was solved, so it
  // keeps its answer and only the others are solved again.
  QpStatus ConvexSolve(const StepProblem& problem, bool with_slacks, SteadyClock::time_point deadline,
                       int& iterations, bool from_last_answer = false) {
    if (!from_last_answer) current_ = GreedyOf(problem, *guidance_, greedy_);
    touched_.assign(problem.uavs.size(), 0);
    // A UAV whose straight velocity breaks a keep-out row is solved with its rows from the start,
    // pairs or not; every later answer meets them, so the set only has to be found once.
    if (!from_last_answer) {
      keep_out_working_.assign(problem.uavs.size(), 0);
      for (std::size_t r = 0; r < problem.obstacle_rows.size(); ++r) {
        const std::size_t k = static_cast<std::size_t>(problem.obstacle_rows[r].uav);
        if (ObstacleRowViolation(problem, r, current_[k]) > 0.0) keep_out_working_[k] = touched_[k] = 1;
      }
    }
    moved_.clear();
    for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
      if (!working_[i] || (from_last_answer && !normal_changed_[i])) continue;
      touched_[problem.pairs[i].a] = touched_[problem.pairs[i].b] = 1;
    }
    // After a re-linearisation current_ met every row before it, so only the pairs that it gave
    // new normals can now be violated.
    for (std::size_t i = 0; i < problem.pairs.size(); ++i)
      if (!working_[i] && (!from_last_answer || normal_changed_[i])) AddIfViolated(problem, i);
    int round = 0;
    for (;;) {
      working_problem_.pairs.clear();
      working_problem_.obstacle_rows.clear();
      for (std::size_t k = 0; k < keep_out_working_.size(); ++k)
        if (keep_out_working_[k]) working_problem_.obstacle_rows.push_back(ObstacleRow{static_cast<int>(k)});
      working_index_.clear();
      for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
        if (!working_[i]) continue;
        working_problem_.pairs.push_back(problem.pairs[i]);
        working_index_.push_back(static_cast<int>(i));
      }
      decomposition_.Build(working_problem_);
      for (int c = 0; c < decomposition_.cluster_count(); ++c) {
        if (std::none_of(decomposition_.ClusterUavsBegin(c), decomposition_.ClusterUavsEnd(c),
                         [&](int k) { return touched_[k] != 0; }))
          continue;
        decomposition_.Extract(working_problem_, c, component_);
        component_end_.clear();
        component_mid_.clear();
        component_horizon_.clear();
        component_pairs_.clear();
        for (const int* it = decomposition_.ClusterPairsBegin(c); it != decomposition_.ClusterPairsEnd(c); ++it) {
          component_pairs_.push_back(working_index_[*it]);
          component_end_.push_back(end_normals_[working_index_[*it]]);
          component_mid_.push_back(mid_normals_[working_index_[*it]]);
          component_horizon_.push_back(horizons_[working_index_[*it]]);
        }
        const QpStatus status =
            SolveComponent(component_, decomposition_.ClusterUavsBegin(c), with_slacks, deadline, iterations);
        if (status != QpStatus::kOptimal) return status;
        decomposition_.Scatter(c, component_velocities_, current_);
        moved_.insert(moved_.end(), decomposition_.ClusterUavsBegin(c), decomposition_.ClusterUavsEnd(c));
      }
      std::fill(touched_.begin(), touched_.end(), 0);
      if (!with_slacks && ++round <= kPruningRounds) PruneSlackPairs(problem);
      if (!AddViolatedPairsOfMoved(problem)) return QpStatus::kOptimal;
    }
  }

  // Drops from the working set the pairs whose every row current_ satisfies with room to spare.
  // Their multipliers are zero, so current_ stays optimal for the components without them and
  // nothing is re-solved; the components then stay those of the binding pairs (random-256: a
  // quarter of the UAVs of the accumulated ones), which is what the later rounds and
  // re-linearisations re-solve. A dropped pair that a later answer violates comes back; each
  // addition raises the objective, so the rounds cannot cycle (and are capped anyway).
  void PruneSlackPairs(const StepProblem& problem) {
    for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
      if (!working_[i]) continue;
      if (guidance_->MovesAsOne(i) || LeastRowRoom(problem, i) <= kPruningRoom) continue;
      working_[i] = 0;
    }
  }

  // By how much current_ satisfies pair i's rows (not a moves-as-one pair's): the least margin of
  // its end and midpoint rows over R, m, and for a pair held inside its circle its no-closing
  // row's d . (v_a - v_b), m^2/s. Negative: a row is violated.
  double LeastRowRoom(const StepProblem& problem, std::size_t i) const {
    const PairConstraint& pair = problem.pairs[i];
    double room = end_normals_[i].dot(AheadMean(problem, i, current_)) - pair.required;
    if (problem.midpoint_checks)
      room = std::min(room, mid_normals_[i].dot(RelativeMeanAt(problem, pair, current_, 0.5)) - pair.required);
    if (HoldsInside(problem, pair, i)) room = std::min(room, Opening(problem, pair, current_));
    return room;
  }

  // Marks pair i (not working) as working, and its UAVs as touched, when current_ violates its
  // rows; true then.
  bool AddIfViolated(const StepProblem& problem, std::size_t i) {
    const PairConstraint& pair = problem.pairs[i];
    const bool violated =
        guidance_->MovesAsOne(i) ? AsOneViolation(problem, pair, current_) > 0.0 : LeastRowRoom(problem, i) < 0.0;
    if (!violated) return false;
    working_[i] = 1;
    touched_[pair.a] = touched_[pair.b] = 1;
    return true;
  }

  // AddIfViolated for the pairs that are not working and hold a UAV of moved_, whose velocities
  // the last round changed; then clears moved_. Every other pair's rows and velocities are as
  // at the last check, when they held, so this marks what a scan of every pair would (a full
  // scan was 17 % of a random-256 step, perf).
  bool AddViolatedPairsOfMoved(const StepProblem& problem) {
    bool added = false;
    ++scan_stamp_;
    for (const int k : moved_) {
      ForEachUnvisitedPairOf(static_cast<std::size_t>(k), [&](std::size_t i) {
        if (!working_[i]) added = AddIfViolated(problem, i) || added;
        return true;
      });
    }
    moved_.clear();
    return added;
  }

  // visit(i) for each pair i of UAV k that no earlier call since the last ++scan_stamp_ has
  // visited, until visit returns false; false then.
  template <class Visit>
  bool ForEachUnvisitedPairOf(std::size_t k, Visit visit) {
    for (int e = incident_first_[k]; e < incident_first_[k + 1]; ++e) {
      const int i = incident_pairs_[e];
      if (pair_scan_stamp_[i] == scan_stamp_) continue;
      pair_scan_stamp_[i] = scan_stamp_;
      if (!visit(static_cast<std::size_t>(i))) return false;
    }
    return true;
  }

  // Each UAV's pairs, as incident_pairs_[incident_first_[k] .. incident_first_[k + 1]).
  void BuildIncidence(const StepProblem& problem) {
    incident_first_.assign(problem.uavs.size() + 1, 0);
    for (const PairConstraint& pair : problem.pairs) ++incident_first_[pair.a + 1], ++incident_first_[pair.b + 1];
    for (std::size_t k = 0; k < problem.uavs.size(); ++k) incident_first_[k + 1] += incident_first_[k];
    incident_pairs_.resize(2 * problem.pairs.size());
    fill_.assign(incident_first_.begin(), incident_first_.end() - 1);
    for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
      incident_pairs_[fill_[problem.pairs[i].a]++] = static_cast<int>(i);
      incident_pairs_[fill_[problem.pairs[i].b]++] = static_cast<int>(i);
    }
    pair_scan_stamp_.assign(problem.pairs.size(), 0);
    scan_stamp_ = 0;
  }

  // d . (v_a - v_b) for the pair's start offset d, m^2/s.
  static double Opening(const StepProblem& problem, const PairConstraint& pair, const std::vector<Vec2>& velocities) {
    const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
    return d.dot(velocities[pair.a] - velocities[pair.b]);
  }

  // One component as one QP: its UAVs' polygons and its working pairs' rows. uav_index[k] is the
  // index in the Solve's problem of the component's UAV k.
  QpStatus SolveComponent(const StepProblem& component, const int* uav_index, bool with_slacks,
                          SteadyClock::time_point deadline, int& iterations) {
    SetUp(component, uav_index);
    return SolveRows(component, with_slacks, deadline, iterations);
  }

  struct FaceGap {
    int faces = 0;
    int begin = 0;
    int end = 0;
    // Face j was left out: extends the run, or spoils it.
    void Skip(int j) {
      if (begin == end) begin = j, end = j + 1;
      else if (j == end) ++end;
      else faces = 0;
    }
  };

  struct UavPolygon {
    int first_row = -1;  // into polygon_rows_; -1 until BuildRows
    int row_count = 0;
    bool hovers = true;  // at its target: no columns
    Vec2 goal = Vec2::Zero();
    Eigen::Matrix2d scale = Eigen::Matrix2d::Identity();          // S: the objective is 1/2 |S (v - goal)|^2
    Eigen::Matrix2d scale_inverse = Eigen::Matrix2d::Identity();  // S^-1 (symmetric)
    bool scaled = false;  // S != I
    // What the rows are built from: the polygons' orientation (a unit vector), the speed limit
    // (m/s), and whether the progress disc applies.
    Vec2 heading = Vec2(1.0, 0.0);
    double v_max = 0.0;
    bool progress_disc = true;
    // The first speed_rows rows are the speed polygon's, inside which lies |v| <= speed_inner;
    // the rest the progress polygon's, inside which lies |v - progress_centre| <= progress_inner.
    int speed_rows = 0;
    double speed_inner = 0.0;
    Vec2 progress_centre = Vec2::Zero();
    double progress_inner = 0.0;
    // The faces each polygon left out as unable to bind (QpRowGroup's gap); faces 0 when they
    // are not one run of consecutive faces.
    FaceGap speed_gap;
    FaceGap progress_gap;
    // Its keep-out rows (StepProblem::obstacle_rows) in keep_out_rows_, appended after the
    // progress polygon's.
    int keep_out_first = 0;
    int keep_out_count = 0;
  };

  // The goal and scale of every UAV of the problem; each one's rows of (5) and (7) are built by
  // BuildRows when a component first holds it. Both depend on the UAV alone, so they are built
  // once a step, not once per component solve (the constraint-generation rounds and
  // re-linearisations solve a UAV's component many times), and a UAV of the cluster that no
  // violated pair reaches costs no rows at all.
  void BuildPolygons(const StepProblem& problem) {
    const int uav_count = static_cast<int>(problem.uavs.size());
    polygons_.assign(uav_count, UavPolygon{});
    polygon_rows_.clear();
    BuildKeepOutRows(problem);
    const std::vector<Vec2>& straight = GreedyOf(problem, *guidance_, greedy_);
    for (int k = 0; k < uav_count; ++k) {
      const PlanningUav& uav = problem.uavs[k];
      const UavGuidance& guided = guidance_->Uav(static_cast<std::size_t>(k));
      UavPolygon& polygon = polygons_[k];
      polygon.hovers = !((uav.target - uav.position).norm() > kAtTarget);
      if (polygon.hovers) continue;
      const Vec2 g = (uav.target - uav.position) / problem.tau;
      polygon.goal = relinearise_ ? straight[k] : g;
      // A UAV under the stall rule (UavGuidance::may_retreat) has no progress disc; its speed
      // polygon keeps a turned goal on a vertex.
      const Vec2 facing = guided.turn != 0.0 && relinearise_ ? straight[k] : g;
      polygon.heading = facing.norm() > 0.0 ? Vec2(facing / facing.norm()) : Vec2(1.0, 0.0);
      polygon.v_max = uav.v_max;
      polygon.progress_disc = !guided.may_retreat;
      polygon.speed_inner = uav.v_max * kFaceNormals[0].x();
      polygon.progress_centre = g;
      polygon.progress_inner = polygon.progress_disc ? g.norm() * kFaceNormals[0].x() : 0.0;
      const double along = guided.along_track_weight;
      if (relinearise_ && along != 1.0 && straight[k].norm() > 0.0) {
        const Vec2 e = straight[k].normalized();
        const Eigen::Matrix2d outer = e * e.transpose();
        polygon.scale = Eigen::Matrix2d::Identity() + (std::sqrt(along) - 1.0) * outer;
        polygon.scale_inverse = Eigen::Matrix2d::Identity() + (1.0 / std::sqrt(along) - 1.0) * outer;
        polygon.scaled = true;
      }
    }
  }

  // Each UAV's keep-out rows n . v >= (offset - n . p) / tau, grouped by UAV (a counting sort keeps
  // the problem's order within each).
  void BuildKeepOutRows(const StepProblem& problem) {
    keep_out_rows_.clear();
    const std::size_t row_count = problem.obstacle_rows.size();
    if (row_count == 0) return;
    for (const ObstacleRow& row : problem.obstacle_rows) ++polygons_[static_cast<std::size_t>(row.uav)].keep_out_count;
    int first = 0;
    for (UavPolygon& polygon : polygons_) {
      polygon.keep_out_first = first;
      first += polygon.keep_out_count;
    }
    keep_out_rows_.resize(row_count);
    keep_out_fill_.assign(polygons_.size(), 0);
    for (const ObstacleRow& row : problem.obstacle_rows) {
      const std::size_t k = static_cast<std::size_t>(row.uav);
      const Vec2& p = problem.uavs[k].position;
      QpRow qp_row;
      qp_row.Add(0, row.normal.x());
      qp_row.Add(1, row.normal.y());
      qp_row.rhs = (row.offset - row.normal.dot(p)) / problem.tau;
      keep_out_rows_[static_cast<std::size_t>(polygons_[k].keep_out_first + keep_out_fill_[k]++)] = qp_row;
    }
  }

  // The UAV's polygon rows, on columns 0 and 1, appended to polygon_rows_.
  void BuildRows(UavPolygon& polygon) {
    polygon.first_row = static_cast<int>(polygon_rows_.size());
    const Vec2& g = polygon.progress_centre;
    const double reach = g.norm();
    const double speed_apothem = polygon.speed_inner;
    polygon.speed_gap = FaceGap{kSpeedFaces};
    for (int j = 0; j < kSpeedFaces; ++j) {
      const Vec2 normal = Rotated(kFaceNormals[static_cast<std::size_t>(j)], polygon.heading);
      // A face that the whole progress disc satisfies cannot bind.
      if (polygon.progress_disc && normal.dot(g) + reach <= speed_apothem) {
        polygon.speed_gap.Skip(j);
        continue;
      }
      AddUavRow(0, -normal, -speed_apothem, polygon_rows_);
    }
    polygon.speed_rows = static_cast<int>(polygon_rows_.size()) - polygon.first_row;
    if (polygon.progress_disc) {
      const double progress_apothem = polygon.progress_inner;
      polygon.progress_gap = FaceGap{kProgressFaces};
      for (int j = 0; j < kProgressFaces; ++j) {
        // Turned by a further pi: vertex 0 of the progress polygon is hover, opposite the goal.
        const Vec2 normal = -Rotated(kFaceNormals[static_cast<std::size_t>(j)], polygon.heading);
        // A face whose line misses the speed disc cannot bind.
        if (progress_apothem + normal.dot(g) >= polygon.v_max) {
          polygon.progress_gap.Skip(j);
          continue;
        }
        AddUavRow(0, -normal, -progress_apothem - normal.dot(g), polygon_rows_);
      }
    }
    const int progress_end = static_cast<int>(polygon_rows_.size());
    for (int r = 0; r < polygon.keep_out_count; ++r)
      polygon_rows_.push_back(keep_out_rows_[static_cast<std::size_t>(polygon.keep_out_first + r)]);
    polygon.keep_out_count = static_cast<int>(polygon_rows_.size()) - progress_end;
    polygon.row_count = static_cast<int>(polygon_rows_.size()) - polygon.first_row;
    if (polygon.scaled)
      for (int r = polygon.first_row; r < polygon.first_row + polygon.row_count; ++r) ScaleUavRow(polygon, polygon_rows_[r]);
  }

  // The QP runs on w = S v per UAV, where the objective is the projection 1/2 |w - S goal|^2 and
  // a row a . v >= b reads (S^-1 a) . w >= b (S^-1 is symmetric).
  static void ScaleUavRow(const UavPolygon& polygon, QpRow& row) {
    const Vec2 a = polygon.scale_inverse * Vec2(row.value[0], row.value[1]);
    row.value[0] = a.x();
    row.value[1] = a.y();
  }

  // The same for a row built on the component's columns: each UAV's two entries are adjacent.
  void ScaleRow(QpRow& row) const {
    for (int t = 0; t + 1 < row.count; ++t) {
      const int column = row.column[t];
      if (column >= velocity_columns_ || column % 2 != 0 || row.column[t + 1] != column + 1) continue;
      const Vec2 a = column_scale_inverse_[static_cast<std::size_t>(column / 2)] * Vec2(row.value[t], row.value[t + 1]);
      row.value[t] = a.x();
      row.value[t + 1] = a.y();
      ++t;
    }
  }

  // Columns of the free UAVs, the unconstrained optimum g, and the rows of (5) and (7), from the
  // step's polygons: they start rows_, to which SolveRows appends the pairs'.
  void SetUp(const StepProblem& problem, const int* uav_index) {
    const int uav_count = static_cast<int>(problem.uavs.size());
    column_.assign(uav_count, -1);
    int columns = 0;
    for (int k = 0; k < uav_count; ++k)
      if (!polygons_[uav_index[k]].hovers) column_[k] = 2 * columns++;
    velocity_columns_ = 2 * columns;
    goal_.resize(velocity_columns_);
    column_scale_inverse_.resize(static_cast<std::size_t>(columns));
    any_scaled_ = false;
    rows_.clear();
    row_keys_.clear();
    row_groups_.clear();
    for (int k = 0; k < uav_count; ++k) {
      if (column_[k] < 0) continue;
      UavPolygon& polygon = polygons_[uav_index[k]];
      if (polygon.first_row < 0) BuildRows(polygon);
      goal_.segment<2>(column_[k]) = polygon.scale * polygon.goal;
      column_scale_inverse_[static_cast<std::size_t>(column_[k] / 2)] = polygon.scale_inverse;
      any_scaled_ = any_scaled_ || polygon.scaled;
      const int first = static_cast<int>(rows_.size());
      for (int r = polygon.first_row; r < polygon.first_row + polygon.row_count; ++r) {
        QpRow row = polygon_rows_[r];
        row.column[0] += column_[k];
        row.column[1] += column_[k];
        rows_.push_back(row);
        row_keys_.push_back(r);
      }
      const FaceGap& s = polygon.speed_gap;
      const FaceGap& p = polygon.progress_gap;
      const QpRowGroup speed{first, polygon.speed_rows, column_[k], polygon.scale_inverse, Vec2::Zero(),
                             polygon.speed_inner, s.faces, polygon.heading, s.begin, s.end};
      const QpRowGroup progress{first + polygon.speed_rows, polygon.row_count - polygon.speed_rows - polygon.keep_out_count, column_[k],
                                polygon.scale_inverse, polygon.progress_centre, polygon.progress_inner,
                                p.faces, -polygon.heading, p.begin, p.end};
      if (speed.count > 0) row_groups_.push_back(speed);
      if (progress.count > 0) row_groups_.push_back(progress);
    }
  }

  static void AddUavRow(int column, const Vec2& a, double rhs, std::vector<QpRow>& rows) {
    QpRow row;
    row.Add(column, a.x());
    row.Add(column + 1, a.y());
    row.rhs = rhs;
    rows.push_back(row);
  }

  // n . (v_a - v_b) (+ s) >= scale (R + backoff - n . d) / tau, dropping hovering UAVs' terms.
  bool PairRow(const StepProblem& problem, const PairConstraint& pair, const Vec2& normal, double time,
               int slack_column, QpRow& row) const {
    row = QpRow();
    const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
    row.rhs = (pair.required + kSeparationBackoff - normal.dot(d)) / time;
    if (column_[pair.a] >= 0) row.Add(column_[pair.a], normal.x()), row.Add(column_[pair.a] + 1, normal.y());
    if (column_[pair.b] >= 0) row.Add(column_[pair.b], -normal.x()), row.Add(column_[pair.b] + 1, -normal.y());
    if (slack_column >= 0) row.Add(slack_column, 1.0);
    return row.count > 0;
  }

  // Solves the component's rows (SetUp's, then its pairs' for component_end_ / component_mid_);
  // with slacks, one slack per pair covers both of its rows. The answer goes to
  // component_velocities_.
  QpStatus SolveRows(const StepProblem& problem, bool with_slacks, SteadyClock::time_point deadline,
                     int& iterations) {
    const int pair_count = static_cast<int>(problem.pairs.size());
    const int columns = velocity_columns_ + (with_slacks ? pair_count : 0);
    if (with_slacks && columns > kMaxDenseSlackColumns) return QpStatus::kTooLarge;
    const std::size_t uav_row_count = rows_.size();
    QpRow row;
    const auto push = [&](int i, int kind) {
      rows_.push_back(row);
      row_keys_.push_back(PairRowKey(i, kind));
    };
    for (int i = 0; i < pair_count; ++i) {
      const PairConstraint& pair = problem.pairs[i];
      if (guidance_->MovesAsOne(static_cast<std::size_t>(component_pairs_[static_cast<std::size_t>(i)]))) {
        // +-(v_a - v_b) . e <= kAsOneDrift / tau on both axes; never slackened (hover meets it).
        const std::array<Vec2, 4> axes = {Vec2(1.0, 0.0), Vec2(-1.0, 0.0), Vec2(0.0, 1.0), Vec2(0.0, -1.0)};
        for (int axis = 0; axis < 4; ++axis) {
          if (!PairRow(problem, pair, -axes[axis], problem.tau, -1, row)) continue;
          row.rhs = -kAsOneDrift / problem.tau;
          push(i, kAsOneRows + axis);
        }
        // ... and the no-closing row: the drift never closes the estimates, or a pair whose
        // straight lines converge drifts together for as long as its sides stay unknown.
        if (NoClosingRow(problem, pair, -1, row)) push(i, kNoClosingRow);
        continue;
      }
      const int slack = with_slacks ? velocity_columns_ + i : -1;
      const Vec2& end_normal = component_end_[i];
      const Vec2& mid_normal = component_mid_[i];
      if (problem.midpoint_checks && end_normal == mid_normal) {
        // One row: mu(1/2) and mu(1) differ only in the scale of the shortfall.
        const double shortfall = pair.required + kSeparationBackoff -
                                 end_normal.dot(problem.uavs[pair.a].position - problem.uavs[pair.b].position);
        const double time = shortfall > 0.0 ? problem.tau / 2.0 : component_horizon_[i];
        if (PairRow(problem, pair, end_normal, time, slack, row)) push(i, kEndRow);
        continue;
      }
      if (PairRow(problem, pair, end_normal, component_horizon_[i], slack, row)) push(i, kEndRow);
      if (problem.midpoint_checks && PairRow(problem, pair, mid_normal, problem.tau / 2.0, slack, row)) push(i, kMidRow);
    }
    for (int i = 0; i < pair_count; ++i) {
      const PairConstraint& pair = problem.pairs[i];
      if (HoldsInside(problem, pair, static_cast<std::size_t>(component_pairs_[static_cast<std::size_t>(i)])) &&
          NoClosingRow(problem, pair, with_slacks ? velocity_columns_ + i : -1, row))
        push(i, kNoClosingRow);
    }
    if (any_scaled_)
      for (std::size_t r = uav_row_count; r < rows_.size(); ++r) ScaleRow(rows_[r]);
    unconstrained_.resize(columns);
    unconstrained_.head(velocity_columns_) = goal_;
    if (with_slacks) {
      unconstrained_.tail(pair_count).setConstant(-kSlackCostPerTau / problem.tau);
      for (int i = 0; i < pair_count; ++i) {
        QpRow nonnegative;
        nonnegative.Add(velocity_columns_ + i, 1.0);
        rows_.push_back(nonnegative);
        row_keys_.push_back(kNoRowKey);
      }
    }
    // Deterministic budget: far above the active-set changes a solve needs (about one per
    // binding row), so only a cycling solve would reach it.
    const int budget = 50 * (static_cast<int>(rows_.size()) + columns) + 100;
    const QpStatus status = SolveLargeOrDense(columns, with_slacks, budget, deadline, iterations);
    component_velocities_.assign(problem.uavs.size(), Vec2::Zero());
    for (std::size_t k = 0; k < problem.uavs.size(); ++k)
      if (column_[k] >= 0)
        component_velocities_[k] = column_scale_inverse_[static_cast<std::size_t>(column_[k] / 2)] * x_.segment<2>(column_[k]);
    return status;
  }

  // Row keys, stable over one cluster Solve: a polygon row's index in polygon_rows_ (>= 0), or
  // for a pair row -1 - (kRowKindsPerPair * cluster pair + kind); the slack mode's own rows have
  // none. They let a re-solve find the rows that were active when the same rows were last solved,
  // whatever the component and the row order are now.
  static constexpr int kAsOneRows = 0;  // kinds 0 to 3: the four drift rows of a pair moving as one
  static constexpr int kEndRow = 4;     // the end (or single) row
  static constexpr int kMidRow = 5;
  static constexpr int kNoClosingRow = 6;
  static constexpr int kRowKindsPerPair = 8;
  static constexpr int kNoRowKey = std::numeric_limits<int>::min();
  int PairRowKey(int component_pair, int kind) const {
    return -1 - (kRowKindsPerPair * component_pairs_[static_cast<std::size_t>(component_pair)] + kind);
  }
  char& RowWasActive(int key) {
    if (key >= 0) {
      if (static_cast<std::size_t>(key) >= polygon_row_active_.size()) polygon_row_active_.resize(polygon_rows_.size(), 0);
      return polygon_row_active_[static_cast<std::size_t>(key)];
    }
    return pair_row_active_[static_cast<std::size_t>(-1 - key)];
  }

  // A component of at least kWorkingSetColumns columns is first solved by WorkingSetQp from the
  // rows that were active when each of its rows was last solved (the rounds and
  // re-linearisations of a cluster re-solve the same rows, with new normals and in components
  // that merge and split). WorkingSetQp answers only with a KKT certificate; without one, and for
  // every smaller component, the dense dual method solves from scratch. Both give the unique
  // optimum; only the rounding differs.
  QpStatus SolveLargeOrDense(int columns, bool with_slacks, int budget, SteadyClock::time_point deadline,
                             int& iterations) {
    const bool large = columns >= kWorkingSetColumns && !with_slacks;
    if (large) {
      guess_.clear();
      for (std::size_t r = 0; r < rows_.size(); ++r)
        if (RowWasActive(row_keys_[r])) guess_.push_back(static_cast<int>(r));
      if (!guess_.empty()) {
        const WorkingSetOutcome outcome =
            working_set_qp_.Solve(unconstrained_, rows_, guess_, kWorkingSetChangesPerColumn * columns, deadline, x_);
        iterations += working_set_qp_.factorisations() + working_set_qp_.updates();
        if (outcome == WorkingSetOutcome::kDeadline) return QpStatus::kDeadline;
        if (outcome == WorkingSetOutcome::kCertified) {
          RememberActive(working_set_qp_.active());
          return QpStatus::kOptimal;
        }
      }
    }
    const QpStatus status = qp_.Solve(unconstrained_, rows_, row_groups_, budget, deadline, x_);
    iterations += qp_.iterations();
    if (large && status == QpStatus::kOptimal) RememberActive(qp_.active());
    return status;
  }

  void RememberActive(const std::vector<int>& active) {
    for (const int key : row_keys_) RowWasActive(key) = 0;
    for (const int r : active) RowWasActive(row_keys_[static_cast<std::size_t>(r)]) = 1;
  }

  // New normals at the last answer, each still satisfied by it (so the objective cannot rise):
  // separate end and midpoint normals, mu(1)/|mu(1)| and mu(1/2)/|mu(1/2)|. A pair under the
  // chord rule (KeepsChordInHalfPlane) keeps its whole chord from d to d + (v_a - v_b) h in one
  // half-plane instead: the normal nearest to that end's direction within the arc n . d >= R, so
  // the means cannot pass closer than R (less the drift) anywhere inside the step, however fast.
  //
  // UpdateNormals is a function of the pair's velocities that returns its own answer unchanged
  // when applied again, so after the first call of a Solve only the pairs of UAVs whose velocity
  // changed since the last call are updated: late re-linearisations move a few components, and
  // updating every pair of the cluster each time made the whole cost grow with the cluster.
  void RelineariseAt(const StepProblem& problem, const std::vector<Vec2>& velocities) {
    normal_changed_.assign(problem.pairs.size(), 0);
    const auto update = [&](std::size_t i) {
      const Vec2 end_before = end_normals_[i], mid_before = mid_normals_[i];
      UpdateNormals(problem, velocities, i);
      normal_changed_[i] = end_normals_[i] != end_before || mid_normals_[i] != mid_before;
    };
    if (relinearised_at_.size() != velocities.size()) {
      for (std::size_t i = 0; i < problem.pairs.size(); ++i) update(i);
    } else {
      ++scan_stamp_;
      for (std::size_t k = 0; k < velocities.size(); ++k) {
        if (velocities[k] == relinearised_at_[k]) continue;
        ForEachUnvisitedPairOf(k, [&](std::size_t i) {
          update(i);
          return true;
        });
      }
    }
    relinearised_at_ = velocities;
  }

  // Accept(problem, after) for an `after` that differs from an accepted `before` only in some
  // UAVs: only their motion rows and their pairs can have changed.
  bool AcceptChange(const StepProblem& problem, const std::vector<Vec2>& before, const std::vector<Vec2>& after) {
    ++scan_stamp_;
    for (std::size_t k = 0; k < after.size(); ++k) {
      if (after[k] == before[k]) continue;
      if (UavMotionViolation(problem, *guidance_, k, after[k]) > kFeasibilityTolerance) return false;
      const bool pairs_hold = ForEachUnvisitedPairOf(
          k, [&](std::size_t i) { return !(PairViolation(problem, *guidance_, i, after) > kFeasibilityTolerance); });
      if (!pairs_hold) return false;
    }
    return true;
  }

  // Pair i's normals for Relinearise.
  void UpdateNormals(const StepProblem& problem, const std::vector<Vec2>& velocities, std::size_t i) {
    const PairConstraint& pair = problem.pairs[i];
    const Vec2 d = problem.uavs[pair.a].position - problem.uavs[pair.b].position;
    const Vec2 end = AheadMean(problem, i, velocities);
    const Vec2 mid = RelativeMeanAt(problem, pair, velocities, 0.5);
    const double separation = d.norm();
    if (KeepsChordInHalfPlane(pair, separation)) {
      const Vec2 normal = NearestWithinArc(d, pair.required + kSeparationBackoff, end);
      if (normal.dot(end) >= pair.required) {
        end_normals_[i] = mid_normals_[i] = normal;
        return;
      }
      if (end_normals_[i] == mid_normals_[i] && end_normals_[i].dot(d) >= pair.required - kOnTheCircle) return;
    }
    if (end.norm() > 0.0) end_normals_[i] = end / end.norm();
    if (mid.norm() > 0.0) mid_normals_[i] = mid / mid.norm();
  }

  // qp's objective (see the top of the file), which the re-linearisations must not raise.
  double VelocityChange(const StepProblem& problem, const std::vector<Vec2>& velocities) {
    const std::vector<Vec2>& straight = GreedyOf(problem, *guidance_, greedy_);
    double sum = 0.0;
    for (std::size_t k = 0; k < problem.uavs.size(); ++k)
      sum += 0.5 * (polygons_[k].scale * (velocities[k] - straight[k])).squaredNorm();
    return sum;
  }

  static SolverDetail Detail(QpStatus status, Stage stage) {
    return {static_cast<int>(status), std::string("qp: ") + AsString(status), StageName(stage)};
  }

  bool Accept(const StepProblem& problem, const std::vector<Vec2>& velocities) const {
    return MaxViolation(problem, *guidance_, velocities) <= kFeasibilityTolerance;
  }

  StepSolution HoverWithWork(const StepProblem& problem, int iterations) {
    StepSolution solution = HoverSolution(problem, SolveStatus::kFallback, true);
    solution.detail = Detail(QpStatus::kDeadline, Stage::kHover);
    solution.iterations = iterations;
    return solution;
  }

  // The rows with a penalised slack per pair: always feasible (hover and large slacks), and
  // still within (5) and (7) exactly. Separation may fall short; the step says kFallback.
  StepSolution SlackFallback(const StepProblem& problem, SteadyClock::time_point deadline, int iterations) {
    ResetNormals(problem);
    std::fill(horizons_.begin(), horizons_.end(), problem.tau);
    working_.assign(problem.pairs.size(), 0);
    const QpStatus status = ConvexSolve(problem, true, deadline, iterations);
    if (status == QpStatus::kDeadline) return HoverWithWork(problem, iterations);
    if (status == QpStatus::kTooLarge) {
      StepSolution hover = HoverSolution(problem, SolveStatus::kFallback, false);
      hover.detail = Detail(status, Stage::kHover);
      hover.iterations = iterations;
      return hover;
    }
    if (status != QpStatus::kOptimal || MotionViolation(problem, *guidance_, current_) > kFeasibilityTolerance) {
      StepSolution failed = HoverSolution(problem, SolveStatus::kFailed, false);
      failed.detail = Detail(status, Stage::kSlack);
      failed.iterations = iterations;
      return failed;
    }
    StepSolution solution;
    solution.status = SolveStatus::kFallback;
    solution.detail = Detail(status, Stage::kSlack);
    solution.velocities = current_;
    solution.objective = StepObjective(problem, solution.velocities);
    solution.iterations = iterations;
    return solution;
  }

  PlannerSettings settings_;
  bool relinearise_ = true;
  const StepGuidance* guidance_ = &kNoGuidance;  // the running SolveGuided's, for the cluster it plans
  Stage answer_stage_ = Stage::kLookAheadRows;  // the stage whose answer Relinearise refines
  bool no_closing_rows_ = true;  // the current stage's: see HoldsInside and RunFallbackChain
  // Workspace kept between steps and clusters.
  DualActiveSetQp qp_;
  WorkingSetQp working_set_qp_;
  std::vector<int> row_keys_;  // per row of rows_, see PairRowKey
  std::vector<char> polygon_row_active_;  // per row of polygon_rows_: active when last solved
  std::vector<char> pair_row_active_;     // per cluster pair and row kind: the same
  std::vector<int> component_pairs_;      // per pair of the component: its index in the cluster
  std::vector<int> guess_;
  StepDecomposition decomposition_;
  StepProblem working_problem_;
  StepProblem kept_problem_;  // HoldInsidePairsWhereTheyAre's rows, when the step's have no answer
  StepProblem component_;
  std::vector<int> working_index_;
  std::vector<char> working_;
  std::vector<char> touched_;
  std::vector<char> normal_changed_;  // per pair: by the last Relinearise
  std::vector<int> incident_first_;  // per UAV + 1, see BuildIncidence
  std::vector<int> incident_pairs_;
  std::vector<int> fill_;
  std::vector<int> moved_;  // UAVs whose current_ the last round changed (repeats allowed)
  std::vector<unsigned> pair_scan_stamp_;  // per pair: the scan that last checked it
  unsigned scan_stamp_ = 0;
  std::vector<int> column_;  // component UAV -> first of its two columns, -1 when it hovers
  int velocity_columns_ = 0;
  Eigen::VectorXd goal_;
  Eigen::VectorXd unconstrained_;
  Eigen::VectorXd x_;
  std::vector<UavPolygon> polygons_;  // per UAV of the Solve's problem
  std::vector<QpRow> polygon_rows_;
  std::vector<QpRow> keep_out_rows_;  // per UAV's keep_out_first.., unscaled, on columns 0 and 1
  std::vector<int> keep_out_fill_;
  std::vector<char> keep_out_working_;  // per UAV: its keep-out rows are in the convex program
  std::vector<Eigen::Matrix2d> column_scale_inverse_;  // per UAV of the component with columns
  bool any_scaled_ = false;
  std::vector<QpRowGroup> row_groups_;  // the polygons of rows_'s first rows (SetUp's), for the solver's scan
  std::vector<QpRow> rows_;
  std::vector<Vec2> end_normals_;  // per pair of the cluster
  std::vector<Vec2> mid_normals_;
  std::vector<Vec2> component_end_;  // per pair of the component being solved
  std::vector<Vec2> component_mid_;
  std::vector<double> horizons_;  // per pair of the cluster, s
  std::vector<double> component_horizon_;
  std::vector<Vec2> component_velocities_;
  std::vector<Vec2> current_;
  std::vector<Vec2> relinearised_at_;  // the velocities of the last Relinearise; empty before the first
  std::vector<Vec2> greedy_;  // only for guidance without StepGuidance::greedy
};

}  // namespace

std::unique_ptr<GuidedStepPlanner> MakeQpPlanner(const PlannerSettings& settings) {
  return std::make_unique<QpPlanner>(settings, true);
}

std::unique_ptr<GuidedStepPlanner> MakeHalfPlaneQpPlanner(const PlannerSettings& settings) {
  return std::make_unique<QpPlanner>(settings, false);
}

}  // namespace ecaso::internal
