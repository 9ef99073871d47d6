#include "hardware/mavlink/frames.hpp"

#include <cmath>

namespace gpa::mavlink {

namespace {

double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

const Eigen::Matrix3d& fluFromFrd() {
  static const Eigen::Matrix3d m = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return m;
}

}  // namespace

Eigen::Matrix3d FrameConvention::worldFromNed() const {
  Eigen::Matrix3d r;
  r.col(0) << std::cos(north_yaw), std::sin(north_yaw), 0.0;
  r.col(1) << std::sin(north_yaw), -std::cos(north_yaw), 0.0;
  r.col(2) << 0.0, 0.0, -1.0;
  return r;
}

Eigen::Vector3d nedToWorldPoint(const FrameConvention& c, const Eigen::Vector3d& ned) {
  return c.origin + c.worldFromNed() * ned;
}
Eigen::Vector3d worldToNedPoint(const FrameConvention& c, const Eigen::Vector3d& world) {
  return c.worldFromNed().transpose() * (world - c.origin);
}
Eigen::Vector3d nedToWorldVector(const FrameConvention& c, const Eigen::Vector3d& ned) {
  return c.worldFromNed() * ned;
}
Eigen::Vector3d worldToNedVector(const FrameConvention& c, const Eigen::Vector3d& world) {
  return c.worldFromNed().transpose() * world;
}
Eigen::Vector3d frdToFlu(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }

Eigen::Quaterniond nedFrdToWorldFlu(const FrameConvention& c, const Eigen::Quaterniond& q_nf) {
  const Eigen::Matrix3d r = c.worldFromNed() * q_nf.normalized().toRotationMatrix() * fluFromFrd();
  return Eigen::Quaterniond(r).normalized();
}
Eigen::Quaterniond worldFluToNedFrd(const FrameConvention& c, const Eigen::Quaterniond& q_wb) {
  const Eigen::Matrix3d r =
      c.worldFromNed().transpose() * q_wb.normalized().toRotationMatrix() * fluFromFrd();
  return Eigen::Quaterniond(r).normalized();
}

double worldYawToHeading(const FrameConvention& c, double yaw) {
  return wrapAngle(c.north_yaw - yaw);
}
double headingToWorldYaw(const FrameConvention& c, double heading) {
  return wrapAngle(c.north_yaw - heading);
}

SetPositionTargetLocalNed toSetpointMessage(const FrameConvention& c,
                                            const link::TrajectorySetpoint& s) {
  const Eigen::Vector3f p = worldToNedPoint(c, s.position).cast<float>();
  const Eigen::Vector3f v = worldToNedVector(c, s.velocity).cast<float>();
  const Eigen::Vector3f a = worldToNedVector(c, s.acceleration).cast<float>();
  SetPositionTargetLocalNed m;
  m.coordinate_frame = mav::kFrameLocalNed;
  m.type_mask = type_mask::kPositionVelocityAccelerationYaw;
  m.x = p.x(), m.y = p.y(), m.z = p.z();
  m.vx = v.x(), m.vy = v.y(), m.vz = v.z();
  m.afx = a.x(), m.afy = a.y(), m.afz = a.z();
  m.yaw = static_cast<float>(worldYawToHeading(c, s.yaw));
  m.yaw_rate = static_cast<float>(-s.yaw_rate);
  return m;
}

link::TrajectorySetpoint fromSetpointMessage(const FrameConvention& c,
                                             const SetPositionTargetLocalNed& m) {
  auto used = [&](std::uint16_t bits) { return (m.type_mask & bits) == 0; };
  link::TrajectorySetpoint s;
  const Eigen::Vector3d p(m.x, m.y, m.z), v(m.vx, m.vy, m.vz), a(m.afx, m.afy, m.afz);
  if (used(type_mask::kX | type_mask::kY | type_mask::kZ)) s.position = nedToWorldPoint(c, p);
  if (used(type_mask::kVx | type_mask::kVy | type_mask::kVz)) s.velocity = nedToWorldVector(c, v);
  if (used(type_mask::kAx | type_mask::kAy | type_mask::kAz))
    s.acceleration = nedToWorldVector(c, a);
  if (used(type_mask::kYaw)) s.yaw = headingToWorldYaw(c, m.yaw);
  if (used(type_mask::kYawRate)) s.yaw_rate = -m.yaw_rate;
  return s;
}

}  // namespace gpa::mavlink
