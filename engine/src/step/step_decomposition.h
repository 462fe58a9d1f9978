// The conflict graph of a step and its connected components.
//
// Pairs of a StepProblem are the edges of a graph on its UAVs. Two UAVs in different components
// share no constraint, and the objective is a sum over UAVs, so each component ("cluster") is an
// independent program: the joint optimum is the union of the clusters' optima. A UAV in no pair
// is alone with (5) and (7), whose optimum is the closed-form GreedyVelocity.
#pragma once

#include "ecaso/planner.h"
#include "step/step_guidance.h"

#include <vector>

namespace ecaso::internal {

class StepDecomposition {
 public:
  /// Union-find over problem.pairs. Clusters are numbered by their smallest UAV index, and list
  /// their UAVs, pairs and keep-out rows in increasing index order, so the split does not depend on pair order.
  void Build(const StepProblem& problem);

  int cluster_count() const { return static_cast<int>(cluster_first_uav_.size()) - 1; }
  /// UAVs in no pair and with no keep-out row, in increasing index order.
  const std::vector<int>& isolated() const { return isolated_; }
  int LargestClusterSize() const;

  /// Cluster c as a problem of its own: its UAVs re-indexed 0.. in increasing order, its pairs
  /// with a and b re-indexed, its keep-out rows with their UAV and faces re-indexed, tau and midpoint_checks as in the whole problem. Reuses sub's
  /// capacity.
  void Extract(const StepProblem& problem, int cluster, StepProblem& sub) const;
  /// The same with the cluster's share of the guidance, indexed as `sub`: its UAVs' and pairs'
  /// entries (each vector empty where the whole one is), and look_ahead as in the whole.
  void Extract(const StepProblem& problem, const StepGuidance& guidance, int cluster, StepProblem& sub,
               StepGuidance& sub_guidance) const;
  /// Writes a cluster's velocities (indexed as in Extract) into the whole problem's vector.
  void Scatter(int cluster, const std::vector<Vec2>& cluster_velocities, std::vector<Vec2>& velocities) const;
  /// The UAV indices (into the whole problem) of cluster c.
  const int* ClusterUavsBegin(int cluster) const { return cluster_uavs_.data() + cluster_first_uav_[cluster]; }
  const int* ClusterUavsEnd(int cluster) const { return cluster_uavs_.data() + cluster_first_uav_[cluster + 1]; }
  /// The pair indices (into the whole problem) of cluster c, in the order Extract lists them.
  const int* ClusterPairsBegin(int cluster) const { return cluster_pairs_.data() + cluster_first_pair_[cluster]; }
  const int* ClusterPairsEnd(int cluster) const { return cluster_pairs_.data() + cluster_first_pair_[cluster + 1]; }

 private:
  int Find(int uav);

  std::vector<int> parent_;
  std::vector<int> cluster_of_root_;
  std::vector<int> local_index_;  // UAV -> index within its cluster
  std::vector<int> cluster_uavs_;  // concatenated, cluster by cluster
  std::vector<int> cluster_first_uav_;
  std::vector<int> cluster_pairs_;
  std::vector<int> cluster_first_pair_;
  std::vector<int> cluster_rows_;  // obstacle rows, concatenated cluster by cluster
  std::vector<int> cluster_first_row_;
  std::vector<int> cluster_of_uav_;
  std::vector<int> fill_;
  std::vector<int> isolated_;
};

}  // namespace ecaso::internal
