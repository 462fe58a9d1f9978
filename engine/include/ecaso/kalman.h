// Per-UAV Kalman filter: the paper's constant-velocity model (Sec. V-A) with errata section 6.
//
// State S = [x, y, vx, vy] (m, m/s). The commanded velocity u is the known control input: the
// simulator moves the true UAV by u * tau, so before each prediction the velocity half of the
// state is set to u with zero variance, then S- = F S and P- = F P F^T + Q with
//   F = [I  tau I; 0 I],  G = [tau^2/2 I; tau I],  Q = q G G^T,  H = [I 0],  R = sigma^2 I.
// The first fix initialises the position with P0 = sigma^2 I (the fix's own variance; the
// paper's sigma/2 mixes units). With q = 0 the position variance after n fixes is sigma^2 / n.
#pragma once

#include <Eigen/Core>

namespace ecaso {

class KalmanFilter {
 public:
  using State = Eigen::Vector4d;
  using Covariance = Eigen::Matrix4d;

  KalmanFilter(double tau, double gps_sigma, double process_noise);

  /// Starts from the first fix z (m).
  void Initialize(const Eigen::Vector2d& first_fix);
  /// Starts from the mean of `fixes` fixes of a UAV at rest (its pad): P0 = R / fixes.
  void Initialize(const Eigen::Vector2d& mean_of_fixes, int fixes);
  /// Moves the estimate over one step flown at the commanded velocity (m/s).
  void Predict(const Eigen::Vector2d& commanded_velocity);
  /// Standard update: K = P- H^T (H P- H^T + R)^-1, x = x- + K (z - H x-), P = (I - K H) P-.
  void Update(const Eigen::Vector2d& fix);

  // A track of traffic that takes no commands: the same model with the velocity a state.
  /// Starts from the first fix and a velocity of mean `velocity`, per-axis variance
  /// `velocity_variance` (m/s)^2.
  void InitializeTrack(const Eigen::Vector2d& first_fix, const Eigen::Vector2d& velocity, double velocity_variance);
  /// Moves the estimate over one step at its own velocity estimate: S- = F S, P- = F P F^T + Q.
  void PredictTrack();
  /// The update with a velocity report too (H = I, R = diag(sigma^2, sigma^2, s_v^2, s_v^2)).
  void UpdateWithVelocity(const Eigen::Vector2d& fix, const Eigen::Vector2d& velocity, double velocity_sigma);
  /// Position covariance the model predicts `ahead` seconds from now (m^2): P_pp + ahead (P_pv +
  /// P_vp) + ahead^2 P_vv, plus the process noise of one step when `ahead` > 0.
  Eigen::Matrix2d PredictedPositionCovariance(double ahead) const;
  Eigen::Vector2d Velocity() const { return state_.tail<2>(); }

  Eigen::Vector2d Position() const { return state_.head<2>(); }
  const State& state() const { return state_; }
  const Covariance& covariance() const { return covariance_; }
  /// Per-axis position variance the filter predicts for t + tau (m^2): the larger axis of
  /// P + Q's position block, as the plan's uncertainty under planner.uncertainty = "filter".
  double PredictedPositionVariance() const;
  /// The position block of P + Q: the estimate's covariance with one step's process noise, m^2.
  Eigen::Matrix2d PositionCovarianceWithProcessNoise() const;

 private:
  Eigen::Matrix4d transition_;      // F
  Eigen::Matrix4d process_noise_;   // Q
  Eigen::Matrix2d measurement_noise_;  // R
  State state_ = State::Zero();
  Covariance covariance_ = Covariance::Zero();
};

/// The vertical channel of a 3D UAV: state [z, vz] (m, m/s), the same model on one axis,
///   F = [1 tau; 0 1],  G = [tau^2/2; tau],  Q = q G G^T,  H = [1 0],  R = P0 = sigma_v^2.
/// The 3D model is block-diagonal per axis, so this beside KalmanFilter is the 6-state filter.
/// With q = 0 the altitude variance after n fixes is sigma_v^2 / n.
class VerticalKalmanFilter {
 public:
  using State = Eigen::Vector2d;
  using Covariance = Eigen::Matrix2d;

  VerticalKalmanFilter(double tau, double gps_sigma_vertical, double process_noise);

  void Initialize(double first_fix);
  /// Starts from the mean of `fixes` fixes of a UAV at rest: P0 = R / fixes.
  void Initialize(double mean_of_fixes, int fixes);
  /// Moves the estimate over one step flown at the commanded climb rate (m/s).
  void Predict(double commanded_velocity);
  void Update(double fix);

  // A track of traffic that takes no commands, as KalmanFilter's.
  void InitializeTrack(double first_fix, double velocity, double velocity_variance);
  void PredictTrack();
  void UpdateWithVelocity(double fix, double velocity, double velocity_sigma);

  double Position() const { return state_(0); }
  double Velocity() const { return state_(1); }
  double PositionVariance() const { return covariance_(0, 0); }
  const State& state() const { return state_; }
  const Covariance& covariance() const { return covariance_; }
  /// Altitude variance the filter predicts for t + tau (m^2): P_zz + Q_zz.
  double PredictedPositionVariance() const;

 private:
  double tau_ = 1.0;
  Eigen::Matrix2d process_noise_ = Eigen::Matrix2d::Zero();  // Q
  double measurement_noise_ = 1.0;                           // R
  State state_ = State::Zero();
  Covariance covariance_ = Covariance::Zero();
};

}  // namespace ecaso
