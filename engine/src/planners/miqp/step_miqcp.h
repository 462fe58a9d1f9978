// The per-step mixed-binary program of errata section 4, solver-free.
//
// StepMiqcp holds the convex MIQCP in the flat form a MINLP solver wants, with exact first and
// second derivatives; it has no third-party types, so tests can check it directly. Its
// objective, progress and speed rows are the shared step model's (step_rows.h, with
// ProgressScaling::kPerDistance); the face, cover and keep-out rows are its own. The
// Bonmin::TMINLP that forwards to it lives only in bonmin_step_minlp.cpp, as do all Bonmin and
// Ipopt types (Drake style).
//
// A disjunction ("group") is a pair's, or a keep-out row's (StepProblem::obstacle_rows) that has
// faces whose start holds (face.normal . p >= face.offset): the row itself, or any one of those
// faces at the step's end (the start holds it already, so it holds over the whole step). Groups
// are the pairs' first (group i is pairs[i]), then the keep-outs'. A keep-out row with no such
// face is a plain row, in every node and without a binary.
//
// Variables x: v_0x, v_0y, ..., v_{K-1}x, v_{K-1}y (m/s), then one binary per face of each
// group, group by group. Rows g(x), in this order:
//   progress, one per UAV (Eq. 5):  (|p + v tau - T|^2 - |p - T|^2) / (2 max(|p - T|, 1 mm)) <= 0 (m)
//   speed, one per UAV (Eq. 7):     |v|^2 <= v_max^2                               ((m/s)^2)
//   face j of pair (a, b):          n_j . (v_a - v_b) tau - M_j b_j >= rhs' - M_j - n_j . (p_a - p_b)
//                                   i.e. n_j . mu >= rhs' - M_j (1 - b_j)          (m)
//                                   with rhs' = rhs + kRowTolerance, a back-off from Ipopt's tolerance
//   face j of a keep-out of UAV a:  n_j . v_a tau - M_j b_j >= rhs' - M_j - n_j . p_a (m), with
//                                   rhs' = offset + the back-off, at most kRowTolerance and at most
//                                   the start's own margin, so that hover keeps every row it meets
//   midpoint face j of a pair (with StepProblem::midpoint_checks):
//                                   n_j . mu(1/2) >= rhs' - M'_j (1 - b_j), the same binary (m)
//   cover, one per group:           sum_j b_j = 1 for a pair, sum_j b_j >= 1 for a keep-out
//   plain keep-out row:             n . v_a tau >= rhs' - n . p_a                  (m)
// The chosen face's half-plane then holds at t + tau/2 and t + tau, so by convexity over the
// whole second half-step, and the pair cannot swap sides inside a step unseen (see StepProblem).
// Faces that no velocity within the speed limits reaches are fixed to b = 0; a face that every
// such velocity satisfies is fixed to b = 1.
// Objective: sum_k |p_k + v_k tau - T_k|^2 (m^2).
#pragma once

#include "step/planners_internal.h"
#include "step/step_rows.h"

#include <vector>

namespace ecaso::internal {

class StepMiqcp {
 public:
  /// Rebuilds the program for a new step in place; vectors keep their capacity between steps.
  /// disjunctions[i] belongs to problem.pairs[i].
  void Load(const StepProblem& problem, const std::vector<Disjunction>& disjunctions);
  /// Starting point: these velocities and, per pair, b = 1 on the best-satisfied face only.
  void SetStart(const std::vector<Vec2>& velocities);

  int num_uavs() const { return static_cast<int>(uavs_.size()); }
  int num_pairs() const { return pair_count_; }
  /// Pairs, then keep-outs with faces: every disjunction of the program.
  int num_groups() const { return static_cast<int>(pairs_.size()); }
  int num_faces() const { return static_cast<int>(faces_.size()); }
  int num_plain_rows() const { return static_cast<int>(plain_rows_.size()); }
  int num_variables() const { return 2 * num_uavs() + num_faces(); }
  int num_face_rows() const { return midpoints_ ? num_faces() + pair_face_count_ : num_faces(); }
  int num_constraints() const { return 2 * num_uavs() + num_face_rows() + num_groups() + num_plain_rows(); }
  int num_jacobian_nonzeros() const {
    const int keep_out_faces = num_faces() - pair_face_count_;
    return 4 * num_uavs() + 5 * (num_face_rows() - keep_out_faces) + 3 * keep_out_faces + num_faces() +
           2 * num_plain_rows();
  }
  int num_hessian_nonzeros() const { return 2 * num_uavs(); }

  bool IsBinary(int variable) const { return variable >= 2 * num_uavs(); }
  bool IsLinearConstraint(int row) const { return row >= 2 * num_uavs(); }
  /// Big-M of a face, m: the least M that keeps the row valid for every |v| <= v_max when b = 0.
  double FaceBigM(int face) const { return faces_[face].big_m; }
  /// The same for the face's row at t + tau/2 (0 without midpoint rows).
  double FaceBigMMidpoint(int face) const { return faces_[face].big_m_midpoint; }

  // The program as data, for a solver that reads it directly (disjunctive_branch_and_bound.h).
  double tau() const { return tau_; }
  bool midpoints() const { return midpoints_; }
  const UavRows& uav(int k) const { return uavs_[k]; }
  /// Velocity of UAV k is fixed to zero (at its target; see UavRows::VelocityBound).
  bool Pinned(int k) const { return uavs_[k].VelocityBound() == 0.0; }
  // Groups (pair or keep-out disjunctions), indexed 0 .. num_groups().
  int PairFirstUav(int pair) const { return pairs_[pair].a; }
  /// The pair's second UAV; -1 for a keep-out, whose rows hold its one UAV's end.
  int PairSecondUav(int pair) const { return pairs_[pair].b; }
  int PairFirstFace(int pair) const { return pairs_[pair].first_face; }
  int PairFaceCount(int pair) const { return pairs_[pair].face_count; }
  /// The group's rows also hold at t + tau/2 (pairs with midpoint checks).
  bool PairMidpoints(int pair) const { return midpoints_ && pairs_[pair].b >= 0; }
  /// What the group's rows measure at v = 0: p_a - p_b, or p_a for a keep-out (m).
  Vec2 PairOffset(int pair) const;
  /// What the velocities add to it over the step: (v_a - v_b) tau, or v_a tau (m).
  Vec2 PairStep(int pair, const std::vector<Vec2>& velocities) const;
  const Vec2& FaceNormal(int face) const { return faces_[face].normal; }
  /// The face's right-hand side with its back-off: n . mu >= FaceRhs (m).
  double FaceRhs(int face) const { return faces_[face].rhs + faces_[face].back_off; }
  // Plain keep-out rows: PlainRowNormal . v tau >= PlainRowRhs - PlainRowNormal . p of one UAV.
  int PlainRowUav(int row) const { return plain_rows_[row].uav; }
  const Vec2& PlainRowNormal(int row) const { return plain_rows_[row].normal; }
  /// With its back-off, m.
  double PlainRowRhs(int row) const { return plain_rows_[row].rhs; }
  /// Reachability: a face no velocity within the speed limits reaches is fixed off ...
  bool FaceAllowed(int face) const { return variable_upper_[BinaryColumn(face)] == 1.0; }
  /// ... and a face every such velocity satisfies decides its pair.
  bool FaceForced(int face) const { return variable_lower_[BinaryColumn(face)] == 1.0; }

  const std::vector<double>& variable_lower() const { return variable_lower_; }
  const std::vector<double>& variable_upper() const { return variable_upper_; }
  const std::vector<double>& constraint_lower() const { return constraint_lower_; }
  const std::vector<double>& constraint_upper() const { return constraint_upper_; }
  const std::vector<double>& start() const { return start_; }

  double Objective(const double* x) const;
  void ObjectiveGradient(const double* x, double* gradient) const;
  void Constraints(const double* x, double* g) const;
  double Constraint(int row, const double* x) const;
  /// Triplet layout: row by row, in the row order above.
  void JacobianStructure(int* rows, int* columns) const;
  void JacobianValues(const double* x, double* values) const;
  /// The sparsity of one row (columns may be null) and its values (values may be null).
  int RowGradient(int row, const double* x, int* columns, double* values) const;
  /// Lower triangle of the Lagrangian Hessian: it is diagonal, one entry per velocity component.
  void HessianStructure(int* rows, int* columns) const;
  void HessianValues(double objective_factor, const double* multipliers, double* values) const;

  /// The velocities in x, one per UAV.
  void ExtractVelocities(const double* x, std::vector<Vec2>& velocities) const;

 private:
  struct Pair {
    int a = 0;
    int b = 0;
    int first_face = 0;
    int face_count = 0;
  };
  struct Face {
    int pair = 0;
    Vec2 normal;
    double rhs = 0.0;
    double big_m = 0.0;
    double big_m_midpoint = 0.0;  ///< the same least M for the row at t + tau/2
    double back_off = kRowTolerance;
  };
  struct PlainRow {
    int uav = 0;
    Vec2 normal;
    double rhs = 0.0;  ///< with its back-off
  };
  /// Adds keep-out row `row` as a group or a plain row.
  void AddKeepOut(const StepProblem& problem, const ObstacleRow& row);
  /// v_max,a + v_max,b, or v_max,a: times tau, the most the velocities can move PairOffset (m/s).
  double PairSpeed(int pair) const;

  int ProgressRow(int uav) const { return uav; }
  int SpeedRow(int uav) const { return num_uavs() + uav; }
  /// A face row's face, the part of the step it looks at (s) and its Big-M.
  struct FaceRowTerms {
    int face = 0;
    double step = 0.0;
    double big_m = 0.0;
  };
  /// row must be a face or midpoint face row.
  FaceRowTerms DecodeFaceRow(int row) const;

  int FaceRow(int face) const { return 2 * num_uavs() + face; }
  int MidpointFaceRow(int face) const { return 2 * num_uavs() + num_faces() + face; }
  int CoverRow(int pair) const { return 2 * num_uavs() + num_face_rows() + pair; }
  int PlainRowIndex(int row) const { return 2 * num_uavs() + num_face_rows() + num_groups() + row; }
  int BinaryColumn(int face) const { return 2 * num_uavs() + face; }

  double tau_ = 1.0;
  bool midpoints_ = false;
  std::vector<UavRows> uavs_;
  std::vector<Pair> pairs_;
  std::vector<Face> faces_;
  std::vector<PlainRow> plain_rows_;
  int pair_count_ = 0;
  int pair_face_count_ = 0;  ///< faces of the pairs, which come first; only they have midpoint rows
  std::vector<double> variable_lower_;
  std::vector<double> variable_upper_;
  std::vector<double> constraint_lower_;
  std::vector<double> constraint_upper_;
  std::vector<double> start_;
};

}  // namespace ecaso::internal
