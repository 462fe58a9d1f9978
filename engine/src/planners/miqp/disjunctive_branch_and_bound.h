// An exact branch-and-bound over the step MIQCP (step_miqcp.h) that branches on the pairs'
// disjunctions themselves rather than on big-M binaries: miqp's default solver.
//
// A node fixes one face for some pairs. Its relaxation keeps only those faces (the other pairs
// are dropped, so its optimum bounds every point below the node from beneath) and the plain
// keep-out rows, together with the two discs per UAV (speed, Eq. 7: |v| <= v_max; progress, Eq. 5: |v - g| <= |g|, with
// g = (T - p) / tau). In v the objective sum |p + v tau - T|^2 is tau^2 sum |v - g|^2, so the
// relaxation is a projection of g onto a convex set. It is solved by outer approximation: the
// discs are replaced by tangent cuts, the projection QP onto that polygon is solved exactly by
// the dual active-set method (dual_active_set_qp.h), and cuts are added at each disc the
// optimum leaves by more than kDiscTolerance: the tangent at its radial projection (which cuts
// the point off) and the tangent where the UAV's optimum would lie were the face multipliers
// final (the projection onto its two discs of the point its face rows pull it to). Every polygon
// contains the node's set, so each round's optimum is a certified lower bound; the last one is
// also a point within kDiscTolerance of the discs, i.e. the node's optimum. Tangent cuts are
// valid at every node of the step: a node starts from the cuts that held its UAVs' last optima.
//
// A keep-out row with faces is a disjunction like a pair's ("pair" below means either; see
// step_miqcp.h), its rows on one UAV's end only.
// A node whose point satisfies some allowed face of every pair (within kFaceTolerance of the
// program's rows) is feasible for the whole program and closes with a candidate; otherwise it
// branches on the pair whose best face is violated most, one child per allowed face, nearest
// face first. Nodes are explored best-bound first (ties: deepest first) and pruned when their
// bound is within kPruneTolerance of the incumbent. A node is one relaxation solved.
#pragma once

#include "solvers/dual_active_set_qp.h"
#include "step/planners_internal.h"
#include "planners/miqp/step_miqcp.h"

#include <Eigen/Core>

#include <vector>

namespace ecaso::internal {

enum class BranchAndBoundOutcome {
  kProvenOptimal,    ///< the tree is exhausted: velocities (or the given incumbent) are optimal
  kInfeasible,       ///< the tree is exhausted and nothing is feasible (no incumbent given)
  kNodeLimit,        ///< node_limit relaxations solved; bound is certified
  kDeadline,         ///< the wall clock ran out; bound is certified
  kNumerical,        ///< a relaxation could not be solved to a point; bound is still certified
};
const char* AsString(BranchAndBoundOutcome outcome);

struct BranchAndBoundSettings {
  /// Nodes per run, >= 1: a node is one relaxation solved, as a Bonmin node is one NLP.
  int node_limit = 1000;
  SteadyClock::time_point deadline = SteadyClock::time_point::max();
};

struct BranchAndBoundResult {
  BranchAndBoundOutcome outcome = BranchAndBoundOutcome::kNumerical;
  /// True when the search found a point better than the incumbent it was given; then
  /// velocities (one per UAV, m/s) and objective (m^2) are that point's.
  bool improved = false;
  std::vector<Vec2> velocities;
  double objective = 0.0;
  /// Certified lower bound on the program's optimum, m^2 (+infinity when proven infeasible).
  double bound = 0.0;
  int nodes = 0;           ///< relaxations solved (the root's included)
  int qp_iterations = 0;   ///< active-set changes, summed over every QP of the run
};

class DisjunctiveBranchAndBound {
 public:
  /// Relaxation points within this of each disc count as on it, m/s.
  static constexpr double kDiscTolerance = 1e-9;
  /// A face holds when n . mu >= FaceRhs - this, m (FaceRhs carries kRowTolerance, 1e-6 m).
  static constexpr double kFaceTolerance = 1e-9;
  /// Nodes whose bound is above incumbent - kPruneTolerance max(1, |incumbent|) are pruned.
  static constexpr double kPruneTolerance = 1e-9;

  /// Solves `program`. incumbent (may be null) is a feasible point, one velocity per UAV, whose
  /// objective is incumbent_objective: nodes that cannot beat it are pruned, and when nothing
  /// does the result is kProvenOptimal with improved = false. Workspaces keep their capacity
  /// between calls.
  void Solve(const StepMiqcp& program, const std::vector<Vec2>* incumbent, double incumbent_objective,
             const BranchAndBoundSettings& settings, BranchAndBoundResult& result);

 private:
  enum class NodeState { kPoint, kInfeasible, kDeadline, kNumerical };
  struct Cut {
    Vec2 normal;  ///< unit outward normal of the disc at the tangent point
    double rhs = 0.0;  ///< normal . v <= rhs
    int node = -1;     ///< the node whose QP holds it as a row (node_stamp_)
  };
  struct OpenNode {
    double parent_bound = 0.0;
    int depth = 0;
    int sequence = 0;  ///< creation order: a deterministic last tie-break
    int choices = 0;   ///< offset of its num_pairs face choices in choice_arena_
  };
  /// Max-heap order of open_: the lowest bound first, then the deepest, then the oldest.
  struct Later {
    bool operator()(const OpenNode& x, const OpenNode& y) const;
  };
  // One run's search state, reset by PushRoot.
  struct Search {
    double best = 0.0;       ///< incumbent objective, m^2 (+infinity when none)
    int slots = 0;           ///< choice slots the arena holds
    int sequence = 0;        ///< next OpenNode::sequence
    bool stopped = false;    ///< a limit ended the search; result.outcome says which
    bool numerical = false;  ///< some relaxation could not be solved
    double numerical_bound = 0.0;  ///< least bound over those unsolved nodes, m^2
  };

  // The steps of Solve, in order.
  /// Each UAV's landing and greedy velocity, an empty cut pool, and the pairs a forced face decides.
  void PrepareStep(const StepMiqcp& program);
  /// Resets the search with incumbent objective `best` and opens the root node.
  void PushRoot(const StepMiqcp& program, double best);
  /// Sets result.outcome to kNodeLimit or kDeadline and returns true when one is reached.
  bool LimitReached(const BranchAndBoundSettings& settings, BranchAndBoundResult& result);
  OpenNode PopBestNode();
  /// Solves the node's relaxation, then closes it with a candidate, prunes it or branches on
  /// it. False when the deadline stopped it; the node is then open again.
  bool ExploreNode(const StepMiqcp& program, const OpenNode& node, SteadyClock::time_point deadline,
                   BranchAndBoundResult& result);
  /// The undecided pair whose best face velocities_ violate most beyond kFaceTolerance, or -1.
  int PickBranchPair(const StepMiqcp& program, const int* choices) const;
  /// velocities_ satisfy the whole program: keeps them when they beat the incumbent.
  void UpdateIncumbent(const StepMiqcp& program, BranchAndBoundResult& result);
  /// Bounds the node from its relaxation value and opens a child per allowed face of
  /// branch_pair that the bound does not prune.
  void Branch(const StepMiqcp& program, const OpenNode& node, const int* choices, int branch_pair,
              double relaxation_value);
  /// Sum of squared distances (m/s)^2 to a face over a matching of the other violated pairs on
  /// UAVs disjoint from branch_pair's and from each other.
  double MatchedDistances(const StepMiqcp& program, const int* choices, int branch_pair);
  void FinishStatus(BranchAndBoundResult& result) const;

  bool Prunable(double node_bound) const;
  /// A free slot of choice_arena_ (which may grow and so move).
  int TakeSlot(int pair_count);
  void PushOpen(const OpenNode& node);

  NodeState SolveRelaxation(const StepMiqcp& program, const int* choices, SteadyClock::time_point deadline,
                            double& bound);
  /// Distance (m/s, in the pair's velocity coordinates) from velocities_ to the face's rows,
  /// and its least over the pair's allowed faces (+infinity when none can hold).
  double FaceDistance(const StepMiqcp& program, int pair, int face) const;
  double PairDistance(const StepMiqcp& program, int pair) const;
  /// The pair's least violation over its allowed faces at velocities_, m; <= 0 when one holds.
  double PairViolation(const StepMiqcp& program, int pair) const;
  double FaceShortfall(const StepMiqcp& program, int pair, int face) const;
  bool AddCutIfViolated(int uav, const Vec2& center, double radius, const Vec2& v);
  /// The tangent cut of a disc at the boundary point nearest `near`.
  void AddTangentAt(int uav, const Vec2& center, double radius, const Vec2& near);
  /// Projection of point onto {|v| <= v_max} ∩ {|v - landing| <= |landing|}, m/s.
  static Vec2 ProjectOntoLens(const Vec2& point, double v_max, const Vec2& landing);
  void AddCutRow(int uav, int cut_index);

  // Per step: each UAV's landing velocity g, its greedy velocity (the projection of g onto
  // its two discs) and its pool of tangent cuts.
  std::vector<Vec2> landing_;
  std::vector<Vec2> greedy_;
  std::vector<Vec2> pull_;
  std::vector<std::vector<Cut>> cuts_;  ///< per UAV, every tangent cut of the step
  std::vector<std::vector<int>> working_cuts_;  ///< per UAV: cuts active at its last optimum
  std::vector<char> decided_;  ///< per pair: a forced face holds for every velocity
  // Per node.
  std::vector<int> column_;    ///< per UAV: its first QP column, -1 when not in the QP
  std::vector<int> qp_uavs_;
  std::vector<QpRow> rows_;
  std::vector<std::pair<int, int>> row_cut_;  ///< per row: (UAV, cut) or (-1, -1) for a face row
  int node_stamp_ = 0;
  Eigen::VectorXd u_, x_;
  std::vector<Vec2> velocities_;
  DualActiveSetQp qp_;
  int qp_iterations_ = 0;
  // The tree.
  std::vector<int> choice_arena_;
  std::vector<OpenNode> open_;
  std::vector<int> free_slots_;
  std::vector<std::pair<double, int>> child_order_;
  std::vector<std::pair<double, int>> matching_order_;
  std::vector<char> uav_used_;
  Search search_;
};

}  // namespace ecaso::internal
