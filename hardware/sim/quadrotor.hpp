// The simulated quadrotor: rigid-body Newton-Euler dynamics with four first-order motors, a
// quadratic drag and a floor (hardware/README.md, The simulator). The parameters follow the
// authors' simulator (uav_simulator/so3_quadrotor_simulator, Quadrotor.cpp).
//
// Written by hand: no Debian package provides a quadrotor simulator as a C++ library.
//
// Conventions (planner/README.md, Conventions): world z up; body x forward, y left, z up; the
// attitude quaternion maps body to world; angular velocity in the body frame. SI units, rotor
// speeds in rpm.
//
// Equations of motion (Lee, Leok, McClamroch 2010, eqs. 2-5, with z up instead of their z down):
//   p' = v
//   m v' = -m g e3 + f R e3 - c |v| v                 f = kf sum_i w_i^2
//   R' = R hat(Omega)                                  (as a quaternion: q' = q (0, Omega) / 2)
//   J Omega' = M - Omega x J Omega                     M from the rotor layout below
//   w_i' = (w_cmd_i - w_i) / tau                       first-order motor lag, w_cmd clamped
//
// Rotor layout: "+" as in the authors' simulator, arm length L from the centre to each rotor.
//   motor 0: front (+x), motor 1: rear (-x)   spin clockwise seen from above (reaction torque +z)
//   motor 2: left  (+y), motor 3: right (-y)  spin counter-clockwise (reaction torque -z)
//   Mx = kf L (w2^2 - w3^2),  My = kf L (w1^2 - w0^2),  Mz = km (w0^2 + w1^2 - w2^2 - w3^2)
// This is the allocation matrix of Lee et al. eq. 1 for this layout (see `allocate`).
//
// Integration: `step` is one classical RK4 step of the rigid body; the motor lag is integrated
// exactly (an exponential towards the clamped command, evaluated at each RK4 stage), so the rotor
// speeds never leave their limits. The quaternion is normalised after every step. The runtime
// calls `step` at 1 kHz (dt = 1 ms), as the authors' simulator integrates; nothing here assumes
// that rate, but the accuracy figures in the tests are for it. No allocation per step.
//
// The floor is the plane z = 0: during a step the floor's normal force cancels any downward
// acceleration of a drone resting on it, and after the step a drone below it is put back on it
// with its downward velocity removed (an inelastic contact; no friction, the attitude is free).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>

#include "hardware/link/vehicle.hpp"

namespace gpa::sim {

using Vector4d = Eigen::Matrix<double, 4, 1>;

struct QuadrotorParams {
  double mass = 0.98;                                  // kg, the authors' simulated vehicle
  Eigen::Vector3d inertia{2.64e-3, 2.64e-3, 4.96e-3};  // kg m^2, principal moments (Jxx, Jyy, Jzz)
  double arm_length = 0.26;  // m, centre to rotor ("+" layout, see the header comment)
  double kf = 8.98e-9;       // N / rpm^2: thrust of one rotor = kf w^2
  double km = 0.07 * (3.0 * 0.062) * 8.98e-9;  // N m / rpm^2: reaction torque of a rotor = km w^2
                                               // (the authors' 0.07 (3 * 0.062) kf)
  double motor_time_constant = 1.0 / 30.0;     // s, first-order lag of the rotor speed
  double rpm_min = 1200.0;                     // rpm, idle speed: commands below are raised to it
  double rpm_max = 35000.0;                    // rpm, full speed: commands above are cut to it
  // Quadratic drag: F = -c |v| v with c in N / (m/s)^2. The authors' 0.1 pi 0.26^2 = 0.0212,
  // i.e. rho C_d / 2 = 0.1 kg/m^3 over a disc of radius 0.26 m (rho = 1.2 kg/m^3, C_d = 0.17).
  double drag_coefficient = 0.1 * std::numbers::pi * 0.26 * 0.26;
  double gravity = 9.81;          // m/s^2
  double collision_radius = 0.2;  // m, the sphere the world's collision checks use
};

// Everything the dynamics integrate.
struct QuadrotorState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();            // world, m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();            // world, m/s
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body -> world, unit
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();    // body frame, rad/s
  Vector4d motor_rpm = Vector4d::Zero();                         // rotor speeds, rpm (motors 0..3)
};

// The allocation of Lee et al. eq. 1 for the "+" layout: squared rotor speeds (rpm^2) -> total
// thrust f (N, along body z) and body moments M (N m), stacked as [f, Mx, My, Mz].
Vector4d allocate(const QuadrotorParams& params, const Vector4d& rpm_squared);
// Its inverse: [f, Mx, My, Mz] -> squared rotor speeds (not clamped; may be negative).
Vector4d allocateInverse(const QuadrotorParams& params, const Vector4d& wrench);

class Quadrotor {
 public:
  // Throws std::invalid_argument naming the field when a parameter is not finite or not positive
  // (or the rpm limits are not ordered).
  explicit Quadrotor(const QuadrotorParams& params = {});

  // Hover at `position` with heading `yaw` (rad about world z): zero velocity and rates, every
  // rotor at hoverRpm() (with a hover command, the drone stays put). Time restarts at 0. A
  // position below the floor is raised to it. Throws std::invalid_argument on non-finite input.
  void reset(const Eigen::Vector3d& position, double yaw = 0.0);
  // Replace the whole state (tests, scenario starts). The quaternion is normalised and the rotor
  // speeds are clamped to the limits. Throws std::invalid_argument naming a non-finite field.
  void setState(const QuadrotorState& state);

  // Advance by dt (s, > 0) with the rotors commanded to `commanded_rpm` (clamped to
  // [rpm_min, rpm_max]). Throws std::invalid_argument naming the field ("dt",
  // "commanded_rpm[2]") when an input is not finite, or dt not positive.
  void step(double dt, const Vector4d& commanded_rpm);

  const QuadrotorState& state() const { return state_; }
  const QuadrotorParams& params() const { return params_; }
  double time() const { return time_; }  // s since reset
  // Linear acceleration (world, m/s^2, gravity included: 0 in hover) at the end of the last step,
  // with the floor's normal force; what an estimator would report. Zero after reset.
  const Eigen::Vector3d& acceleration() const { return acceleration_; }
  // True when the drone touched or rested on the floor during the last step.
  bool floorContact() const { return floor_contact_; }
  // The rotor speed at which the four rotors together carry the weight: sqrt(m g / (4 kf)).
  double hoverRpm() const;
  // The state as the link reports it (the simulator's estimate is the truth).
  link::VehicleState vehicleState() const;

 private:
  struct Derivative {
    Eigen::Vector3d dp, dv;
    Eigen::Vector4d dq;  // quaternion coefficients, Eigen order (x, y, z, w)
    Eigen::Vector3d dw;
  };
  // The rigid-body derivative at (v, q, Omega) with the rotors at rpm, floor force included
  // when on_floor.
  Derivative derivative(const Eigen::Vector3d& v, const Eigen::Vector4d& q,
                        const Eigen::Vector3d& omega, const Vector4d& rpm, bool on_floor) const;

  QuadrotorParams params_;
  QuadrotorState state_;
  Eigen::Vector3d acceleration_ = Eigen::Vector3d::Zero();
  double time_ = 0.0;
  bool floor_contact_ = false;
};

}  // namespace gpa::sim
