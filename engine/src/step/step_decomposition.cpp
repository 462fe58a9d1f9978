#include "step/step_decomposition.h"

#include <algorithm>
#include <numeric>

namespace ecaso::internal {

int StepDecomposition::Find(int uav) {
  int root = uav;
  while (parent_[root] != root) root = parent_[root];
  while (parent_[uav] != root) {
    const int next = parent_[uav];
    parent_[uav] = root;
    uav = next;
  }
  return root;
}

void StepDecomposition::Build(const StepProblem& problem) {
  const int uav_count = static_cast<int>(problem.uavs.size());
  const int pair_count = static_cast<int>(problem.pairs.size());
  parent_.resize(uav_count);
  std::iota(parent_.begin(), parent_.end(), 0);
  std::vector<int>& degree = fill_;
  degree.assign(uav_count, 0);
  for (const PairConstraint& pair : problem.pairs) {
    ++degree[pair.a];
    ++degree[pair.b];
    const int ra = Find(pair.a), rb = Find(pair.b);
    // The smaller index becomes the root, so roots do not depend on the order of the pairs.
    if (ra != rb) parent_[std::max(ra, rb)] = std::min(ra, rb);
  }
  // A UAV with keep-out rows is a cluster even without pairs: the closed form ignores the rows.
  for (const ObstacleRow& row : problem.obstacle_rows) ++degree[row.uav];
  cluster_of_root_.assign(uav_count, -1);
  cluster_of_uav_.assign(uav_count, -1);
  isolated_.clear();
  int clusters = 0;
  for (int k = 0; k < uav_count; ++k) {
    if (degree[k] == 0) {
      isolated_.push_back(k);
      continue;
    }
    const int root = Find(k);
    if (cluster_of_root_[root] < 0) cluster_of_root_[root] = clusters++;
    cluster_of_uav_[k] = cluster_of_root_[root];
  }
  // Counting sorts keep increasing index order inside each cluster.
  cluster_first_uav_.assign(clusters + 1, 0);
  for (int k = 0; k < uav_count; ++k)
    if (cluster_of_uav_[k] >= 0) ++cluster_first_uav_[cluster_of_uav_[k] + 1];
  std::partial_sum(cluster_first_uav_.begin(), cluster_first_uav_.end(), cluster_first_uav_.begin());
  cluster_uavs_.resize(cluster_first_uav_.back());
  local_index_.assign(uav_count, -1);
  fill_.assign(cluster_first_uav_.begin(), cluster_first_uav_.end() - 1);
  for (int k = 0; k < uav_count; ++k) {
    const int c = cluster_of_uav_[k];
    if (c < 0) continue;
    local_index_[k] = fill_[c] - cluster_first_uav_[c];
    cluster_uavs_[fill_[c]++] = k;
  }
  cluster_first_pair_.assign(clusters + 1, 0);
  for (const PairConstraint& pair : problem.pairs) ++cluster_first_pair_[cluster_of_uav_[pair.a] + 1];
  std::partial_sum(cluster_first_pair_.begin(), cluster_first_pair_.end(), cluster_first_pair_.begin());
  cluster_pairs_.resize(pair_count);
  fill_.assign(cluster_first_pair_.begin(), cluster_first_pair_.end() - 1);
  for (int i = 0; i < pair_count; ++i) cluster_pairs_[fill_[cluster_of_uav_[problem.pairs[i].a]]++] = i;
  const int row_count = static_cast<int>(problem.obstacle_rows.size());
  cluster_first_row_.assign(clusters + 1, 0);
  for (const ObstacleRow& row : problem.obstacle_rows) ++cluster_first_row_[cluster_of_uav_[row.uav] + 1];
  std::partial_sum(cluster_first_row_.begin(), cluster_first_row_.end(), cluster_first_row_.begin());
  cluster_rows_.resize(row_count);
  fill_.assign(cluster_first_row_.begin(), cluster_first_row_.end() - 1);
  for (int i = 0; i < row_count; ++i) cluster_rows_[fill_[cluster_of_uav_[problem.obstacle_rows[i].uav]]++] = i;
}

int StepDecomposition::LargestClusterSize() const {
  int largest = 0;
  for (int c = 0; c < cluster_count(); ++c)
    largest = std::max(largest, cluster_first_uav_[c + 1] - cluster_first_uav_[c]);
  return largest;
}

void StepDecomposition::Extract(const StepProblem& problem, int cluster, StepProblem& sub) const {
  sub.tau = problem.tau;
  sub.midpoint_checks = problem.midpoint_checks;
  sub.uavs.clear();
  sub.pairs.clear();
  for (int i = cluster_first_uav_[cluster]; i < cluster_first_uav_[cluster + 1]; ++i)
    sub.uavs.push_back(problem.uavs[cluster_uavs_[i]]);
  for (int i = cluster_first_pair_[cluster]; i < cluster_first_pair_[cluster + 1]; ++i) {
    PairConstraint pair = problem.pairs[cluster_pairs_[i]];
    pair.a = local_index_[pair.a];
    pair.b = local_index_[pair.b];
    sub.pairs.push_back(pair);
  }
  sub.obstacle_rows.clear();
  sub.obstacle_faces.clear();
  for (int i = cluster_first_row_[cluster]; i < cluster_first_row_[cluster + 1]; ++i) {
    ObstacleRow row = problem.obstacle_rows[cluster_rows_[i]];
    row.uav = local_index_[row.uav];
    const int first = static_cast<int>(sub.obstacle_faces.size());
    for (int f = 0; f < row.face_count; ++f) sub.obstacle_faces.push_back(problem.obstacle_faces[row.first_face + f]);
    row.first_face = first;
    sub.obstacle_rows.push_back(row);
  }
}

void StepDecomposition::Extract(const StepProblem& problem, const StepGuidance& guidance, int cluster,
                                StepProblem& sub, StepGuidance& sub_guidance) const {
  Extract(problem, cluster, sub);
  sub_guidance.look_ahead = guidance.look_ahead;
  sub_guidance.uavs.clear();
  sub_guidance.greedy.clear();
  sub_guidance.moves_as_one.clear();
  sub_guidance.previous.clear();
  const bool with_greedy = guidance.greedy.size() == problem.uavs.size();
  const bool with_previous = guidance.previous.size() == problem.uavs.size();
  for (int i = cluster_first_uav_[cluster]; i < cluster_first_uav_[cluster + 1]; ++i) {
    if (!guidance.uavs.empty()) sub_guidance.uavs.push_back(guidance.uavs[cluster_uavs_[i]]);
    if (with_greedy) sub_guidance.greedy.push_back(guidance.greedy[cluster_uavs_[i]]);
    if (with_previous) sub_guidance.previous.push_back(guidance.previous[cluster_uavs_[i]]);
  }
  if (!guidance.moves_as_one.empty())
    for (int i = cluster_first_pair_[cluster]; i < cluster_first_pair_[cluster + 1]; ++i)
      sub_guidance.moves_as_one.push_back(guidance.moves_as_one[cluster_pairs_[i]]);
}

void StepDecomposition::Scatter(int cluster, const std::vector<Vec2>& cluster_velocities,
                                std::vector<Vec2>& velocities) const {
  for (int i = cluster_first_uav_[cluster]; i < cluster_first_uav_[cluster + 1]; ++i)
    velocities[cluster_uavs_[i]] = cluster_velocities[i - cluster_first_uav_[cluster]];
}

}  // namespace ecaso::internal
