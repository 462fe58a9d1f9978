#include "ecaso/kalman.h"

#include <Eigen/Dense>

#include <algorithm>

namespace ecaso {

KalmanFilter::KalmanFilter(double tau, double gps_sigma, double process_noise) {
  transition_.setIdentity();
  transition_(0, 2) = tau;
  transition_(1, 3) = tau;
  Eigen::Matrix<double, 4, 2> control;
  control << tau * tau / 2.0, 0.0, 0.0, tau * tau / 2.0, tau, 0.0, 0.0, tau;
  process_noise_ = process_noise * control * control.transpose();
  measurement_noise_ = gps_sigma * gps_sigma * Eigen::Matrix2d::Identity();
}

void KalmanFilter::Initialize(const Eigen::Vector2d& first_fix) {
  state_.setZero();
  state_.head<2>() = first_fix;
  covariance_.setZero();
  covariance_.topLeftCorner<2, 2>() = measurement_noise_;
}

void KalmanFilter::Initialize(const Eigen::Vector2d& mean_of_fixes, int fixes) {
  Initialize(mean_of_fixes);
  covariance_.topLeftCorner<2, 2>() /= static_cast<double>(fixes);
}

void KalmanFilter::Predict(const Eigen::Vector2d& commanded_velocity) {
  // The command is known exactly, so it replaces the velocity estimate and its uncertainty.
  state_.tail<2>() = commanded_velocity;
  covariance_.bottomRows<2>().setZero();
  covariance_.rightCols<2>().setZero();
  state_ = transition_ * state_;
  covariance_ = transition_ * covariance_ * transition_.transpose() + process_noise_;
}

void KalmanFilter::Update(const Eigen::Vector2d& fix) {
  const Eigen::Vector2d innovation = fix - state_.head<2>();
  const Eigen::Matrix2d innovation_covariance = covariance_.topLeftCorner<2, 2>() + measurement_noise_;
  // P- H^T is the first two columns of P-.
  const Eigen::Matrix<double, 4, 2> gain = covariance_.leftCols<2>() * innovation_covariance.inverse();
  state_ += gain * innovation;
  Eigen::Matrix4d identity_minus_kh = Eigen::Matrix4d::Identity();
  identity_minus_kh.leftCols<2>() -= gain;
  covariance_ = identity_minus_kh * covariance_;
  covariance_ = 0.5 * (covariance_ + covariance_.transpose());
}

void KalmanFilter::InitializeTrack(const Eigen::Vector2d& first_fix, const Eigen::Vector2d& velocity,
                                   double velocity_variance) {
  Initialize(first_fix);
  state_.tail<2>() = velocity;
  covariance_.bottomRightCorner<2, 2>() = velocity_variance * Eigen::Matrix2d::Identity();
}

void KalmanFilter::PredictTrack() {
  state_ = transition_ * state_;
  covariance_ = transition_ * covariance_ * transition_.transpose() + process_noise_;
}

void KalmanFilter::UpdateWithVelocity(const Eigen::Vector2d& fix, const Eigen::Vector2d& velocity, double velocity_sigma) {
  Eigen::Vector4d measured;
  measured << fix, velocity;
  Eigen::Matrix4d noise = Eigen::Matrix4d::Zero();
  noise.topLeftCorner<2, 2>() = measurement_noise_;
  noise.bottomRightCorner<2, 2>() = velocity_sigma * velocity_sigma * Eigen::Matrix2d::Identity();
  const Eigen::Matrix4d gain = covariance_ * (covariance_ + noise).inverse();
  state_ += gain * (measured - state_);
  covariance_ = (Eigen::Matrix4d::Identity() - gain) * covariance_;
  covariance_ = 0.5 * (covariance_ + covariance_.transpose());
}

Eigen::Matrix2d KalmanFilter::PredictedPositionCovariance(double ahead) const {
  const Eigen::Matrix2d cross = covariance_.topRightCorner<2, 2>();
  Eigen::Matrix2d out = covariance_.topLeftCorner<2, 2>() + ahead * (cross + cross.transpose()) +
                        ahead * ahead * covariance_.bottomRightCorner<2, 2>();
  if (ahead > 0.0) out += process_noise_.topLeftCorner<2, 2>();
  return out;
}

Eigen::Matrix2d KalmanFilter::PositionCovarianceWithProcessNoise() const {
  return covariance_.topLeftCorner<2, 2>() + process_noise_.topLeftCorner<2, 2>();
}

double KalmanFilter::PredictedPositionVariance() const {
  const Eigen::Matrix2d predicted = PositionCovarianceWithProcessNoise();
  return std::max(predicted(0, 0), predicted(1, 1));
}

}  // namespace ecaso

namespace ecaso {

VerticalKalmanFilter::VerticalKalmanFilter(double tau, double gps_sigma_vertical, double process_noise)
    : tau_(tau), measurement_noise_(gps_sigma_vertical * gps_sigma_vertical) {
  const Eigen::Vector2d control(tau * tau / 2.0, tau);
  process_noise_ = process_noise * control * control.transpose();
}

void VerticalKalmanFilter::Initialize(double first_fix) {
  state_ = State(first_fix, 0.0);
  covariance_.setZero();
  covariance_(0, 0) = measurement_noise_;
}

void VerticalKalmanFilter::Initialize(double mean_of_fixes, int fixes) {
  Initialize(mean_of_fixes);
  covariance_(0, 0) /= static_cast<double>(fixes);
}

void VerticalKalmanFilter::Predict(double commanded_velocity) {
  // The command is known exactly: it replaces the velocity estimate and its uncertainty.
  state_(1) = commanded_velocity;
  covariance_(0, 1) = covariance_(1, 0) = covariance_(1, 1) = 0.0;
  PredictTrack();
}

void VerticalKalmanFilter::Update(double fix) {
  const double innovation = fix - state_(0);
  const double innovation_variance = covariance_(0, 0) + measurement_noise_;
  const Eigen::Vector2d gain = covariance_.col(0) / innovation_variance;
  state_ += gain * innovation;
  covariance_ -= gain * covariance_.row(0);
  covariance_ = 0.5 * (covariance_ + covariance_.transpose());
}

void VerticalKalmanFilter::InitializeTrack(double first_fix, double velocity, double velocity_variance) {
  Initialize(first_fix);
  state_(1) = velocity;
  covariance_(1, 1) = velocity_variance;
}

void VerticalKalmanFilter::PredictTrack() {
  Eigen::Matrix2d transition = Eigen::Matrix2d::Identity();
  transition(0, 1) = tau_;
  state_ = transition * state_;
  covariance_ = transition * covariance_ * transition.transpose() + process_noise_;
}

void VerticalKalmanFilter::UpdateWithVelocity(double fix, double velocity, double velocity_sigma) {
  const Eigen::Vector2d measured(fix, velocity);
  Eigen::Matrix2d noise = Eigen::Matrix2d::Zero();
  noise(0, 0) = measurement_noise_;
  noise(1, 1) = velocity_sigma * velocity_sigma;
  const Eigen::Matrix2d gain = covariance_ * (covariance_ + noise).inverse();
  state_ += gain * (measured - state_);
  covariance_ = (Eigen::Matrix2d::Identity() - gain) * covariance_;
  covariance_ = 0.5 * (covariance_ + covariance_.transpose());
}

double VerticalKalmanFilter::PredictedPositionVariance() const { return covariance_(0, 0) + process_noise_(0, 0); }

}  // namespace ecaso
