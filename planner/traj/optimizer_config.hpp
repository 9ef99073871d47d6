// Every tunable of the perception-aware spatial-temporal trajectory optimiser (paper Sec. V),
// with its default. assets/config/planner.json holds the same values; the server loads it.
#pragma once

#include "planner/traj/lbfgs.hpp"
#include "planner/traj/penalties.hpp"

namespace gpa::traj {

// The weighting vector lambda of Eq. 7 (plus the explicit speed term J_s).
struct PenaltyWeights {
  double energy = 1.0;        // J_e, control effort (jerk energy)
  double time = 20.0;         // J_t, execution time (Eq. 8)
  double feasibility = 1e4;   // J_d, v/a/j cubic hinges (Eqs. 9-12)
  double collision = 1e5;     // J_c, clearance hinge on the distance field
  double visibility = 100.0;  // J_vis (Eqs. 13-16); 0 disables
  double uniformity = 10.0;   // J_u, uniform spacing of constraint points
  double speed = 1e3;         // J_s, one-sided hinge below the desired speed; 0 disables
};

struct PostCheckConfig {
  double spacing = 0.02;  // m: the fine check samples the trajectory at about this arc length
  double limit_tolerance = 0.05;  // v, a, j may exceed their limits by this fraction
};

struct OptimizerConfig {
  double drone_radius = 0.2;   // m: the trajectory is collision-free when it keeps this distance
  double safety_margin = 0.1;  // m: J_c asks for drone_radius + safety_margin of clearance
  DynamicLimits limits{3.0, 6.0, 30.0};  // vehicle limits; max_v is min(desired speed, limits.v)
  double piece_length = 1.0;  // m: the warm start splits the path into pieces of about this length
  int kappa = 12;             // constraint points per piece (at least; raised so that the
                              // sample spacing v T / kappa stays <= half the clearance)
  int max_kappa = 48;         // cap on the raised kappa
  PenaltyWeights weights;
  VisibilityParams visibility;  // N = 20, rho = 0.8, paper's form
  lbfgs::Parameters solver = [] {
    lbfgs::Parameters p;
    p.memory = 16;
    p.g_epsilon = 0.0;  // gradient test off (only a zero gradient stops): the decrease test below
    p.past = 3;
    p.delta = 1e-3;  // relative decrease over `past` iterations (EGO-Planner-v2 and the authors)
    p.max_iterations = 300;
    return p;
  }();
  PostCheckConfig check;
  int max_restarts = 3;                 // after a failed clearance check: warm restarts ...
  double restart_collision_gain = 4.0;  // ... each with J_c's weight multiplied by this (J_d's
                                        // when the limits were exceeded), ...
  int restart_iterations = 30;          // ... for this many solver iterations
};

}  // namespace gpa::traj
