#include "execute/trajectory.h"

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "datasets/core/error.h"
#include "grasp/collision.h"
#include "grasp/kinematics.h"

namespace pong::execute {
namespace ob = ompl::base;
namespace og = ompl::geometric;

const char* phase_name(TrajectoryPhase p) {
  switch (p) {
    case TrajectoryPhase::Home: return "home";
    case TrajectoryPhase::Transit: return "transit";
    case TrajectoryPhase::Approach: return "approach";
    case TrajectoryPhase::Close: return "close";
    case TrajectoryPhase::Squeeze: return "squeeze";
    case TrajectoryPhase::Lift: return "lift";
  }
  return "?";
}

void TrajectoryOptions::check() const {
  auto pos = [](double v, const char* n) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError(std::string("trajectory option ") + n + ": must be finite and > 0");
  };
  pos(velocity_scale, "velocity_scale");
  if (velocity_scale > 1) throw InputError("trajectory option velocity_scale: must be <= 1");
  pos(hand_acceleration, "hand_acceleration");
  pos(rate_hz, "rate_hz");
  pos(planning_time_s, "planning_time_s");
  pos(check_resolution_rad, "check_resolution_rad");
  if (!(backoff_m >= 0) || !(lift_m >= 0)) throw InputError("trajectory option backoff_m / lift_m: must be >= 0");
  for (double a : arm_acceleration) pos(a, "arm_acceleration");
}

Json TrajectoryOptions::to_json() const {
  return {{"backoff_m", backoff_m}, {"lift_m", lift_m}, {"velocity_scale", velocity_scale},
          {"arm_acceleration_rad_s2", arm_acceleration}, {"hand_acceleration_rad_s2", hand_acceleration},
          {"rate_hz", rate_hz}, {"planning_time_s", planning_time_s}, {"check_resolution_rad", check_resolution_rad},
          {"penetration_tolerance_m", penetration_tolerance_m}, {"seed", seed},
          {"planner", "OMPL RRTConnect (arm joints), FCL distances, rest-to-rest trapezoids per segment"}};
}

Json TrajectoryCheck::to_json() const {
  return {{"ok", ok}, {"violations", violations}, {"min_transit_distance_m", min_transit_distance_m},
          {"min_table_distance_m", min_table_distance_m}, {"max_velocity_ratio", max_velocity_ratio},
          {"max_acceleration_ratio", max_acceleration_ratio}};
}

namespace {

Eigen::VectorXd acceleration_limits(const grasp::RobotModel& model, const TrajectoryOptions& o) {
  Eigen::VectorXd a(model.dof());
  const std::vector<bool> hand = model.hand_joints();
  int arm = 0;
  for (int i = 0; i < model.dof(); ++i)
    a[i] = hand[i] ? o.hand_acceleration
                   : (arm < static_cast<int>(o.arm_acceleration.size()) ? o.arm_acceleration[arm++] : o.hand_acceleration);
  return a;
}

// Collision rules per phase (see trajectory.h); slack >= 0 means valid.
class Checker {
 public:
  Checker(const grasp::RobotModel& m, const std::vector<TriangleMesh>& pieces, const Eigen::Isometry3d& T, double tol)
      : model_(m), kin_(m), world_(m), tol_(tol) {
    world_.set_object(pieces, T);
    world_.set_default_table();
    opt_.gradients = false;
    opt_.self_margin = 0;
    opt_.cutoff = 0.05;
  }
  // Smallest slack of the phase's rules at q; `what` names the limiting pair.
  double slack(const Eigen::VectorXd& q, TrajectoryPhase ph, std::string* what = nullptr) {
    kin_.update(q);
    world_.distances(kin_, opt_, rep_);
    double best = std::numeric_limits<double>::infinity();
    auto consider = [&](double s, const grasp::BodyDistance& d, const char* group) {
      if (s < best) {
        best = s;
        if (what)
          *what = std::string(group) + " " + model_.links()[model_.shapes()[d.shape].link].name + " (" +
                  std::to_string(1e3 * d.distance) + " mm)";
      }
    };
    const bool transit = ph == TrajectoryPhase::Transit || ph == TrajectoryPhase::Home;
    const bool contact = ph == TrajectoryPhase::Close || ph == TrajectoryPhase::Squeeze || ph == TrajectoryPhase::Lift;
    auto raw = [&](const grasp::BodyDistance& d) { return d.distance + model_.shapes()[d.shape].margin; };
    for (const auto& d : rep_.object) {
      if (!d.near) continue;
      const auto& s = model_.shapes()[d.shape];
      if (contact && s.hand && s.link != model_.hand_root()) continue;  // fingers may touch the object
      consider(transit ? d.distance : raw(d) + tol_, d, "object vs");
    }
    if (!contact)
      for (const auto& d : rep_.fingertip)
        if (d.near) consider(transit ? d.distance : raw(d) + tol_, d, "object vs fingertip");
    for (const auto& d : rep_.table)
      if (d.near) consider(transit ? d.distance : raw(d) + tol_, d, "table vs");
    // The squeeze set-points lie 1 cm inside the object and are never reached (the fingertips stop at the
    // surface): finger-finger pairs are not checked while the hand holds them (squeeze, lift).
    const bool squeezing = ph == TrajectoryPhase::Squeeze || ph == TrajectoryPhase::Lift;
    for (const auto& d : rep_.self) {
      if (!d.near) continue;
      if (squeezing && model_.shapes()[d.shape].hand && model_.shapes()[d.other].hand) continue;
      consider(d.distance + (transit ? 0.0 : tol_), d, "self");
    }
    return best;
  }
  double min_table() const { return rep_.min_table(); }
  grasp::Kinematics& kin() { return kin_; }

 private:
  const grasp::RobotModel& model_;
  grasp::Kinematics kin_;
  grasp::CollisionWorld world_;
  grasp::DistanceOptions opt_;
  grasp::DistanceReport rep_;
  double tol_;
};

// 6-D palm pose IK on the arm joints (Levenberg-Marquardt, clamped to the limits).
}  // namespace

Eigen::VectorXd arm_ik_to_palm(const grasp::RobotModel& model, const Eigen::VectorXd& q0, const Eigen::Isometry3d& target) {
  grasp::Kinematics kin(model);
  const std::vector<bool> hand = model.hand_joints();
  std::vector<int> cols;
  for (int i = 0; i < model.dof(); ++i)
    if (!hand[i]) cols.push_back(i);
  const int n = static_cast<int>(cols.size()), palm = model.hand_root();
  Eigen::VectorXd q = model.clamp(q0);
  Eigen::Matrix<double, 6, 1> e;
  Eigen::MatrixXd J(6, n);
  Eigen::Matrix3Xd Jp, Jw;
  auto eval = [&](const Eigen::VectorXd& qq, bool jac) {
    kin.update(qq);
    const Eigen::Isometry3d& P = kin.link_pose(palm);
    e.head<3>() = target.translation() - P.translation();
    e.tail<3>() = grasp::so3_log(target.linear() * P.linear().transpose());
    if (jac) {
      kin.point_jacobian(palm, P.translation(), Jp);
      kin.angular_jacobian(palm, Jw);
      for (int k = 0; k < n; ++k) {
        J.block<3, 1>(0, k) = Jp.col(cols[k]);
        J.block<3, 1>(3, k) = Jw.col(cols[k]);
      }
    }
    return e.squaredNorm();
  };
  double cost = eval(q, true), lambda = 1e-4;
  for (int it = 0; it < 300 && (e.head<3>().norm() > 1e-6 || e.tail<3>().norm() > 1e-5); ++it) {
    Eigen::MatrixXd A = J.transpose() * J;
    A.diagonal().array() += lambda;
    Eigen::VectorXd dq = A.ldlt().solve(J.transpose() * e);
    const double m = dq.cwiseAbs().maxCoeff();
    if (m > 0.3) dq *= 0.3 / m;
    Eigen::VectorXd trial = q;
    for (int k = 0; k < n; ++k) trial[cols[k]] += dq[k];
    trial = model.clamp(trial);
    const auto keep = e;
    const double c = eval(trial, false);
    if (c < cost) {
      q = trial;
      cost = eval(q, true);
      lambda = std::max(lambda / 3, 1e-10);
    } else {
      e = keep;
      lambda *= 10;
      if (lambda > 1e8) break;
    }
  }
  eval(q, false);
  if (e.head<3>().norm() > 1e-4 || e.tail<3>().norm() > 1e-3)
    throw NumericalError("trajectory: arm IK cannot reach the palm pose (" + std::to_string(1e3 * e.head<3>().norm()) +
                         " mm, " + std::to_string(e.tail<3>().norm()) + " rad off; joint limits?)");
  return q;
}

namespace {

struct Trapezoid {
  double T = 0, ta = 0, vs = 0, as = 0;
  // s, sdot, sddot at time t in [0, T] for s: 0 -> 1.
  void eval(double t, double& s, double& sd, double& sdd) const {
    t = std::clamp(t, 0.0, T);
    if (T == 0) {
      s = 1, sd = 0, sdd = 0;
      return;
    }
    if (t < ta) {
      s = 0.5 * as * t * t, sd = as * t, sdd = as;
    } else if (t <= T - ta) {
      s = 0.5 * as * ta * ta + vs * (t - ta), sd = vs, sdd = 0;
    } else {
      const double r = T - t;
      s = 1 - 0.5 * as * r * r, sd = as * r, sdd = -as;
    }
  }
};

Trapezoid trapezoid(const Eigen::VectorXd& delta, const Eigen::VectorXd& vmax, const Eigen::VectorXd& amax) {
  Trapezoid p;
  double vs = std::numeric_limits<double>::infinity(), as = vs;
  for (int j = 0; j < delta.size(); ++j)
    if (std::abs(delta[j]) > 1e-12) {
      vs = std::min(vs, vmax[j] / std::abs(delta[j]));
      as = std::min(as, amax[j] / std::abs(delta[j]));
    }
  if (!std::isfinite(vs)) return p;  // no motion
  if (vs * vs / as >= 1.0) {  // triangle: never reaches vs
    p.ta = std::sqrt(1.0 / as);
    p.T = 2 * p.ta;
    p.vs = as * p.ta;
  } else {
    p.ta = vs / as;
    p.T = 2 * p.ta + (1.0 - vs * vs / as) / vs;
    p.vs = vs;
  }
  p.as = as;
  return p;
}

}  // namespace

void parameterise(const grasp::RobotModel& model, PickTrajectory& traj, const TrajectoryOptions& o) {
  const Eigen::VectorXd vmax = o.velocity_scale * model.velocity(), amax = acceleration_limits(model, o);
  std::vector<Trapezoid> seg;
  std::vector<double> start{0.0};
  for (size_t k = 1; k < traj.waypoints.size(); ++k) {
    seg.push_back(trapezoid(traj.waypoints[k] - traj.waypoints[k - 1], vmax, amax));
    start.push_back(start.back() + seg.back().T);
  }
  traj.duration_s = start.back();
  traj.samples.clear();
  const long n = static_cast<long>(std::floor(traj.duration_s * o.rate_hz + 1e-9));
  size_t k = 0;
  for (long i = 0; i <= n + 1; ++i) {
    const double t = i <= n ? i / o.rate_hz : traj.duration_s;
    if (i == n + 1 && t - n / o.rate_hz < 1e-9) break;  // the end is already a sample
    while (k + 1 < seg.size() && t > start[k + 1]) ++k;
    TrajectorySample s;
    s.t = t;
    if (seg.empty()) {
      s.q = traj.waypoints.front();
      s.qd = s.qdd = Eigen::VectorXd::Zero(s.q.size());
    } else {
      double u, ud, udd;
      seg[k].eval(t - start[k], u, ud, udd);
      const Eigen::VectorXd d = traj.waypoints[k + 1] - traj.waypoints[k];
      s.q = traj.waypoints[k] + u * d;
      s.qd = ud * d;
      s.qdd = udd * d;
      s.phase = traj.waypoint_phase[k + 1];
    }
    traj.samples.push_back(std::move(s));
  }
}

PickTrajectory plan_pick(const grasp::RobotModel& model, const Eigen::VectorXd& q_star, const Eigen::VectorXd& q_new,
                         const std::vector<TriangleMesh>& pieces, const Eigen::Isometry3d& T_world_object,
                         const TrajectoryOptions& o) {
  o.check();
  if (model.mode() != grasp::RobotMode::ArmHand)
    throw InputError("trajectory: needs the arm + hand model (an arm_hand grasp); this grasp is free_hand");
  if (q_star.size() != model.dof() || q_new.size() != model.dof() || !q_star.allFinite() || !q_new.allFinite())
    throw InputError("trajectory: q* / q_new must have " + std::to_string(model.dof()) + " finite values");
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<bool> hand = model.hand_joints();
  std::vector<int> arm;
  for (int i = 0; i < model.dof(); ++i)
    if (!hand[i]) arm.push_back(i);
  Checker checker(model, pieces, T_world_object, o.penetration_tolerance_m);

  // Key configurations.
  const Eigen::VectorXd home = model.home();
  Eigen::VectorXd open = model.preshape();  // hand entries: the preshape (arm entries replaced below)
  auto with_hand = [&](const Eigen::VectorXd& arm_src, const Eigen::VectorXd& hand_src) {
    Eigen::VectorXd q = arm_src;
    for (int i = 0; i < model.dof(); ++i)
      if (hand[i]) q[i] = hand_src[i];
    return q;
  };
  grasp::Kinematics kin(model);
  kin.update(q_star);
  const Eigen::Isometry3d palm = kin.palm_pose();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  long nv = 0;
  for (const TriangleMesh& p : pieces)
    for (Eigen::Index v = 0; v < p.num_vertices(); ++v, ++nv) centroid += T_world_object * Eigen::Vector3d(p.vertices.row(v).transpose());
  centroid /= std::max(nv, 1L);
  // The approach: candidates in order, the first whose approach and close motions pass the phase rules
  // (sampled at check_resolution_rad) is taken. Directions: towards the pieces' centroid, then along the
  // palm's x axis (its approach axis, grasp/initial_guess.h). Open hands: the preshape, then halfway from
  // q* to it, then q* itself (a wide preshape can sweep the thumb through the object). When none passes,
  // the first reachable one is used and check_trajectory reports the collision.
  auto segment_ok = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b, TrajectoryPhase ph) {
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).cwiseAbs().maxCoeff() / o.check_resolution_rad)));
    for (int k = 0; k <= steps; ++k)
      if (checker.slack(a + (b - a) * (static_cast<double>(k) / steps), ph) <= 0) return false;
    return true;
  };
  const Eigen::Vector3d to_centroid = (centroid - palm.translation()).normalized();
  Eigen::VectorXd q_pre, q_grasp_open;
  bool found = false;
  std::string last_ik_error;
  // Hands: the preshape; q* with the fingers backed out of the squeeze (q* - q_new points the tips
  // outward along the contact normals, 1 cm per unit: 2 and 4 cm); halfway from q* to the preshape.
  const std::vector<std::pair<double, Eigen::VectorXd>> hands = {
      {1.0, open},
      {-2.0, model.clamp(q_star + 2.0 * (q_star - q_new))},
      {-4.0, model.clamp(q_star + 4.0 * (q_star - q_new))},
      {0.5, q_star + 0.5 * (open - q_star)}};
  std::string chosen_direction;
  double chosen_fraction = 1.0;
  for (int dir = 0; dir < 2 && !found; ++dir) {
    const Eigen::Vector3d approach = dir == 0 ? to_centroid : Eigen::Vector3d(palm.linear().col(0));
    Eigen::Isometry3d pre = palm;
    pre.translation() -= o.backoff_m * approach;
    Eigen::VectorXd arm_pre;
    try {
      arm_pre = arm_ik_to_palm(model, q_star, pre);
    } catch (const NumericalError& e) {
      last_ik_error = e.what();
      continue;
    }
    for (const auto& [open_fraction, hand_open] : hands) {
      const Eigen::VectorXd pre_q = with_hand(arm_pre, hand_open), open_q = with_hand(q_star, hand_open);
      found = checker.slack(pre_q, TrajectoryPhase::Transit) > 0 && segment_ok(pre_q, open_q, TrajectoryPhase::Approach) &&
              segment_ok(open_q, q_star, TrajectoryPhase::Close);
      if (found || q_pre.size() == 0) {  // the one that passes, else the fallback: the first reachable
        q_pre = pre_q, q_grasp_open = open_q;
        chosen_direction = dir == 0 ? "centroid" : "palm_x", chosen_fraction = open_fraction;
      }
      if (found) break;
    }
  }
  if (q_pre.size() == 0) throw NumericalError(last_ik_error.empty() ? "trajectory: no reachable pre-grasp" : last_ik_error);
  Eigen::Isometry3d up = palm;
  up.translation().z() += o.lift_m;
  const Eigen::VectorXd q_lift = with_hand(arm_ik_to_palm(model, q_new, up), q_new);
  const Eigen::VectorXd home_open = with_hand(home, open);

  std::string what;
  if (checker.slack(home_open, TrajectoryPhase::Transit, &what) <= 0)
    throw NumericalError("trajectory: the home pose (hand open) is in collision: " + what);
  if (checker.slack(q_pre, TrajectoryPhase::Transit, &what) <= 0)
    throw NumericalError("trajectory: the pre-grasp pose is in collision: " + what);

  // RRTConnect in the arm joints, hand open.
  static bool seeded = false;
  if (!seeded) {
    ompl::RNG::setSeed(o.seed);
    seeded = true;
  }
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  const int n = static_cast<int>(arm.size());
  auto space = std::make_shared<ob::RealVectorStateSpace>(n);
  ob::RealVectorBounds bounds(n);
  for (int k = 0; k < n; ++k) {
    bounds.setLow(k, model.lower()[arm[k]]);
    bounds.setHigh(k, model.upper()[arm[k]]);
  }
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  auto to_q = [&](const ob::State* s) {
    Eigen::VectorXd q = home_open;
    const auto* r = s->as<ob::RealVectorStateSpace::StateType>();
    for (int k = 0; k < n; ++k) q[arm[k]] = r->values[k];
    return q;
  };
  ss.setStateValidityChecker([&](const ob::State* s) { return checker.slack(to_q(s), TrajectoryPhase::Transit) > 0; });
  ss.getSpaceInformation()->setStateValidityCheckingResolution(2 * o.check_resolution_rad / space->getMaximumExtent());
  ob::ScopedState<> start(space), goal(space);
  for (int k = 0; k < n; ++k) {
    start[k] = home_open[arm[k]];
    goal[k] = q_pre[arm[k]];
  }
  ss.setStartAndGoalStates(start, goal);
  ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
  const ob::PlannerStatus st = ss.solve(o.planning_time_s);
  if (st != ob::PlannerStatus::EXACT_SOLUTION)
    throw NumericalError("trajectory: no collision-free path from home to the pre-grasp in " +
                         std::to_string(o.planning_time_s) + " s (RRTConnect: " + st.asString() + ")");
  ss.simplifySolution(1.0);
  const og::PathGeometric& path = ss.getSolutionPath();

  PickTrajectory t;
  t.joint_names = model.joint_names();
  t.approach_direction = chosen_direction;
  t.approach_open_fraction = chosen_fraction;
  t.approach_checked = found;
  auto add = [&](const Eigen::VectorXd& q, TrajectoryPhase ph) {
    t.waypoints.push_back(q);
    t.waypoint_phase.push_back(ph);
  };
  add(home, TrajectoryPhase::Home);
  add(home_open, TrajectoryPhase::Home);  // open the hand at home
  for (size_t i = 1; i < path.getStateCount(); ++i) add(to_q(path.getState(i)), TrajectoryPhase::Transit);
  t.planner_waypoints = static_cast<int>(path.getStateCount());
  t.waypoints.back() = with_hand(q_pre, open);  // exactly (the planner held the preshape)
  if ((q_pre - t.waypoints.back()).cwiseAbs().maxCoeff() > 0) add(q_pre, TrajectoryPhase::Transit);  // shape the hand there
  add(q_grasp_open, TrajectoryPhase::Approach);
  add(q_star, TrajectoryPhase::Close);
  add(q_new, TrajectoryPhase::Squeeze);
  add(q_lift, TrajectoryPhase::Lift);
  parameterise(model, t, o);
  for (const auto& s : t.samples)
    if (s.phase == TrajectoryPhase::Lift) {
      kin.update(s.q);
      t.lift_line_deviation_m =
          std::max(t.lift_line_deviation_m, (kin.palm_pose().translation() - palm.translation()).head<2>().norm());
    }
  t.planning_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return t;
}

TrajectoryCheck check_trajectory(const grasp::RobotModel& model, const PickTrajectory& traj,
                                 const std::vector<TriangleMesh>& pieces, const Eigen::Isometry3d& T_world_object,
                                 const TrajectoryOptions& o) {
  TrajectoryCheck c;
  c.min_transit_distance_m = c.min_table_distance_m = std::numeric_limits<double>::infinity();
  auto violate = [&](const std::string& s) {
    c.ok = false;
    if (c.violations.size() < 10) c.violations.push_back(s);
  };
  const Eigen::VectorXd amax = acceleration_limits(model, o);
  Checker checker(model, pieces, T_world_object, o.penetration_tolerance_m);
  const double slack = 1e-9;
  for (size_t i = 0; i < traj.samples.size(); ++i) {
    const TrajectorySample& s = traj.samples[i];
    char at_buf[64];
    std::snprintf(at_buf, sizeof at_buf, "t = %.3f s (%s): ", s.t, phase_name(s.phase));
    const std::string at = at_buf;
    for (int j = 0; j < model.dof(); ++j) {
      if (s.q[j] < model.lower()[j] - slack || s.q[j] > model.upper()[j] + slack)
        violate(at + model.joint_names()[j - model.free_dof()] + " outside its limits");
      const double vr = std::abs(s.qd[j]) / model.velocity()[j], ar = std::abs(s.qdd[j]) / amax[j];
      c.max_velocity_ratio = std::max(c.max_velocity_ratio, vr);
      c.max_acceleration_ratio = std::max(c.max_acceleration_ratio, ar);
      if (vr > 1 + slack) violate(at + model.joint_names()[j - model.free_dof()] + " velocity above its limit");
      if (ar > 1 + slack) violate(at + model.joint_names()[j - model.free_dof()] + " acceleration above its limit");
    }
    // Collisions at the sample and, when the step to the next is larger than the resolution, in between.
    const int sub = i + 1 < traj.samples.size()
                        ? std::max(1, static_cast<int>(std::ceil((traj.samples[i + 1].q - s.q).cwiseAbs().maxCoeff() /
                                                                  o.check_resolution_rad)))
                        : 1;
    for (int k = 0; k < sub; ++k) {
      const Eigen::VectorXd q = k == 0 ? s.q : Eigen::VectorXd(s.q + (traj.samples[i + 1].q - s.q) * (double(k) / sub));
      std::string what;
      const double sl = checker.slack(q, s.phase, &what);
      if (s.phase == TrajectoryPhase::Transit || s.phase == TrajectoryPhase::Home)
        c.min_transit_distance_m = std::min(c.min_transit_distance_m, sl);
      c.min_table_distance_m = std::min(c.min_table_distance_m, checker.min_table());
      if (sl < 0) violate(at + "collision: " + what);
    }
  }
  return c;
}

}  // namespace pong::execute
