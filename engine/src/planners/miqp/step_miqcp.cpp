// The step MIQCP (see step_miqcp.h): solver-free, so tests check it without Bonmin.
#include "planners/miqp/step_miqcp.h"

#include <algorithm>
#include <cmath>

namespace ecaso::internal {

namespace {

// The back-off of a keep-out row or face from Ipopt's tolerance: kRowTolerance, but never more
// than the start's own margin, so that hover still meets every row whose start holds.
double KeepOutBackOff(const Vec2& normal, double offset, const Vec2& position) {
  return std::clamp(normal.dot(position) - offset, 0.0, kRowTolerance);
}

}  // namespace

Vec2 StepMiqcp::PairOffset(int pair) const {
  const Pair& group = pairs_[pair];
  return group.b >= 0 ? Vec2(uavs_[group.a].position() - uavs_[group.b].position()) : uavs_[group.a].position();
}

Vec2 StepMiqcp::PairStep(int pair, const std::vector<Vec2>& velocities) const {
  const Pair& group = pairs_[pair];
  return group.b >= 0 ? Vec2((velocities[group.a] - velocities[group.b]) * tau_) : Vec2(velocities[group.a] * tau_);
}

double StepMiqcp::PairSpeed(int pair) const {
  const Pair& group = pairs_[pair];
  return uavs_[group.a].v_max() + (group.b >= 0 ? uavs_[group.b].v_max() : 0.0);
}

void StepMiqcp::AddKeepOut(const StepProblem& problem, const ObstacleRow& row) {
  const Vec2& position = uavs_[row.uav].position();
  const double row_back_off = KeepOutBackOff(row.normal, row.offset, position);
  auto eligible = [&](const ObstacleFace& face) { return face.normal.dot(position) >= face.offset; };
  int eligible_faces = 0;
  for (int f = 0; f < row.face_count; ++f)
    eligible_faces += eligible(problem.obstacle_faces[static_cast<std::size_t>(row.first_face + f)]) ? 1 : 0;
  if (eligible_faces == 0) {
    plain_rows_.push_back({row.uav, row.normal, row.offset + row_back_off});
    return;
  }
  const int group = num_groups();
  pairs_.push_back({row.uav, -1, num_faces(), 1 + eligible_faces});
  // With |v| <= v_max, n . (p + v tau) >= n . p - |n| v_max tau: the least M that makes the row
  // vacuous at b = 0.
  const double reach = uavs_[row.uav].v_max() * tau_;
  auto add = [&](const Vec2& normal, double offset, double back_off) {
    const double big_m = std::max(0.0, offset + back_off - normal.dot(position) + normal.norm() * reach);
    faces_.push_back({group, normal, offset, big_m, 0.0, back_off});
  };
  // The row itself first, as a pair's face 0 is its own normal.
  add(row.normal, row.offset, row_back_off);
  for (int f = 0; f < row.face_count; ++f) {
    const ObstacleFace& face = problem.obstacle_faces[static_cast<std::size_t>(row.first_face + f)];
    if (eligible(face)) add(face.normal, face.offset, KeepOutBackOff(face.normal, face.offset, position));
  }
}

void StepMiqcp::Load(const StepProblem& problem, const std::vector<Disjunction>& disjunctions) {
  tau_ = problem.tau;
  midpoints_ = problem.midpoint_checks;
  uavs_.clear();
  pairs_.clear();
  faces_.clear();
  plain_rows_.clear();
  for (const PlanningUav& uav : problem.uavs) uavs_.emplace_back(uav, tau_, ProgressScaling::kPerDistance);
  for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
    const PairConstraint& pair = problem.pairs[i];
    const Disjunction& disjunction = disjunctions[i];
    pairs_.push_back({pair.a, pair.b, num_faces(), static_cast<int>(disjunction.normals.size())});
    const Vec2 relative_position = uavs_[pair.a].position() - uavs_[pair.b].position();
    const double closing_reach = (uavs_[pair.a].v_max() + uavs_[pair.b].v_max()) * tau_;
    for (const Vec2& normal : disjunction.normals) {
      // With |v| <= v_max, n . mu(f) >= n . (p_a - p_b) - |n| (v_max,a + v_max,b) f tau, so this M
      // makes the row at step fraction f vacuous at b = 0 and is the tightest such M; a face that
      // always holds needs none.
      auto least_big_m = [&](double fraction) {
        return std::max(0.0, disjunction.rhs + kRowTolerance - normal.dot(relative_position) +
                                 normal.norm() * closing_reach * fraction);
      };
      faces_.push_back({static_cast<int>(i), normal, disjunction.rhs, least_big_m(1.0),
                        midpoints_ ? least_big_m(0.5) : 0.0});
    }
  }
  pair_count_ = num_groups();
  pair_face_count_ = num_faces();
  for (const ObstacleRow& row : problem.obstacle_rows) AddKeepOut(problem, row);

  const int n = num_variables();
  const int m = num_constraints();
  variable_lower_.assign(n, 0.0);
  variable_upper_.assign(n, 1.0);
  constraint_lower_.assign(m, -kSolverInfinity);
  constraint_upper_.assign(m, kSolverInfinity);
  for (int k = 0; k < num_uavs(); ++k) {
    const UavRows& uav = uavs_[k];
    for (int axis = 0; axis < 2; ++axis) {
      variable_lower_[2 * k + axis] = -uav.VelocityBound();
      variable_upper_[2 * k + axis] = uav.VelocityBound();
    }
    constraint_upper_[ProgressRow(k)] = uav.ProgressUpper();
    constraint_upper_[SpeedRow(k)] = uav.SpeedUpper();
  }
  for (int f = 0; f < num_faces(); ++f) {
    const Face& face = faces_[f];
    const Vec2 relative_position = PairOffset(face.pair);
    const double rhs = face.rhs + face.back_off;
    const double lowest_reach = face.normal.dot(relative_position) + face.normal.norm() * PairSpeed(face.pair) * tau_;
    constraint_lower_[FaceRow(f)] = rhs - face.big_m - face.normal.dot(relative_position);
    // A face no velocities within the speed limits can reach is fixed off: fewer binaries to
    // branch on, same feasible set.
    if (lowest_reach < rhs) variable_upper_[BinaryColumn(f)] = 0.0;
    if (midpoints_ && f < pair_face_count_) {
      constraint_lower_[MidpointFaceRow(f)] = rhs - face.big_m_midpoint - face.normal.dot(relative_position);
      const double lowest_reach_midpoint =
          face.normal.dot(relative_position) + face.normal.norm() * PairSpeed(face.pair) * tau_ / 2.0;
      if (lowest_reach_midpoint < rhs) variable_upper_[BinaryColumn(f)] = 0.0;
    }
  }
  for (int p = 0; p < num_groups(); ++p) {
    // Exactly one face of a pair is chosen; any feasible point can pick one of the faces it
    // satisfies, and the equality gives a tighter relaxation than sum >= 1. A keep-out's cover
    // is the paper's sum >= 1.
    constraint_lower_[CoverRow(p)] = 1.0;
    if (p < num_pairs()) constraint_upper_[CoverRow(p)] = 1.0;
    const Pair& pair = pairs_[p];
    for (int f = pair.first_face; f < pair.first_face + pair.face_count; ++f) {
      if (faces_[f].big_m == 0.0 && faces_[f].big_m_midpoint == 0.0) {
        // This face holds for every velocity: the pair is decided before branching.
        variable_lower_[BinaryColumn(f)] = 1.0;
        break;
      }
    }
  }
  for (int r = 0; r < num_plain_rows(); ++r) {
    const PlainRow& row = plain_rows_[r];
    constraint_lower_[PlainRowIndex(r)] = row.rhs - row.normal.dot(uavs_[row.uav].position());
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
  for (int p = 0; p < num_groups(); ++p) {
    const Pair& pair = pairs_[p];
    const Vec2 relative_position = PairOffset(p);
    const Vec2 relative_step = PairStep(p, velocities);
    const Vec2 mu = relative_position + relative_step;
    const Vec2 mu_midpoint = relative_position + 0.5 * relative_step;
    const bool midpoints = PairMidpoints(p);
    // How well a face holds: at the end, and with midpoint rows at the midpoint too.
    // A pair's faces share their rhs; a keep-out's do not.
    auto margin = [&](int f) {
      const double rhs = pair.b >= 0 ? 0.0 : faces_[f].rhs;
      const double end = faces_[f].normal.dot(mu) - rhs;
      return midpoints ? std::min(end, faces_[f].normal.dot(mu_midpoint) - rhs) : end;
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
    total += uavs_[k].Objective(v);
  }
  return total;
}

void StepMiqcp::ObjectiveGradient(const double* x, double* gradient) const {
  for (int k = 0; k < num_uavs(); ++k) {
    const Vec2 gradient_k = uavs_[k].ObjectiveGradient(Vec2(x[2 * k], x[2 * k + 1]));
    gradient[2 * k] = gradient_k.x();
    gradient[2 * k + 1] = gradient_k.y();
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
    return uavs_[row].Progress(Vec2(x[2 * row], x[2 * row + 1]));
  }
  if (row < 2 * k_count) {
    const int k = row - k_count;
    return UavRows::Speed(Vec2(x[2 * k], x[2 * k + 1]));
  }
  if (row < 2 * k_count + num_face_rows()) {
    const FaceRowTerms face_row = DecodeFaceRow(row);
    const Face& face = faces_[face_row.face];
    const Pair& pair = pairs_[face.pair];
    Vec2 relative_velocity(x[2 * pair.a], x[2 * pair.a + 1]);
    if (pair.b >= 0) relative_velocity -= Vec2(x[2 * pair.b], x[2 * pair.b + 1]);
    return face_row.step * face.normal.dot(relative_velocity) - face_row.big_m * x[BinaryColumn(face_row.face)];
  }
  if (row >= PlainRowIndex(0)) {
    const PlainRow& plain = plain_rows_[row - PlainRowIndex(0)];
    return tau_ * plain.normal.dot(Vec2(x[2 * plain.uav], x[2 * plain.uav + 1]));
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
    const Vec2 v = x != nullptr ? Vec2(x[2 * k], x[2 * k + 1]) : Vec2::Zero();
    const Vec2 gradient = uavs_[k].ProgressGradient(v);
    put(2 * k, gradient.x());
    put(2 * k + 1, gradient.y());
  } else if (row < 2 * k_count) {
    const int k = row - k_count;
    const Vec2 v = x != nullptr ? Vec2(x[2 * k], x[2 * k + 1]) : Vec2::Zero();
    const Vec2 gradient = UavRows::SpeedGradient(v);
    put(2 * k, gradient.x());
    put(2 * k + 1, gradient.y());
  } else if (row < 2 * k_count + num_face_rows()) {
    const FaceRowTerms face_row = DecodeFaceRow(row);
    const Face& face = faces_[face_row.face];
    const Pair& pair = pairs_[face.pair];
    put(2 * pair.a, face_row.step * face.normal.x());
    put(2 * pair.a + 1, face_row.step * face.normal.y());
    if (pair.b >= 0) {
      put(2 * pair.b, -face_row.step * face.normal.x());
      put(2 * pair.b + 1, -face_row.step * face.normal.y());
    }
    put(BinaryColumn(face_row.face), -face_row.big_m);
  } else if (row >= PlainRowIndex(0)) {
    const PlainRow& plain = plain_rows_[row - PlainRowIndex(0)];
    put(2 * plain.uav, tau_ * plain.normal.x());
    put(2 * plain.uav + 1, tau_ * plain.normal.y());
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
  for (int k = 0; k < num_uavs(); ++k) {
    const double progress = multipliers != nullptr ? multipliers[ProgressRow(k)] : 0.0;
    const double speed = multipliers != nullptr ? multipliers[SpeedRow(k)] : 0.0;
    const double diagonal = uavs_[k].LagrangianCurvature(objective_factor, progress, speed);
    values[2 * k] = diagonal;
    values[2 * k + 1] = diagonal;
  }
}

void StepMiqcp::ExtractVelocities(const double* x, std::vector<Vec2>& velocities) const {
  velocities.resize(uavs_.size());
  for (int k = 0; k < num_uavs(); ++k) velocities[k] = Vec2(x[2 * k], x[2 * k + 1]);
}

}  // namespace ecaso::internal
