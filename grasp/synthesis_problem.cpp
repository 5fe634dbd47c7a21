#include "grasp/synthesis_problem.h"

#include <algorithm>
#include <cmath>

#include "datasets/core/error.h"
#include "grasp/ferrari_canny.h"

namespace pong::grasp {

const char* objective_name(Objective o) {
  switch (o) {
    case Objective::Pong: return "pong";
    case Objective::MinWeight: return "min_weight";
    case Objective::FerrariCanny: return "ferrari_canny";
  }
  return "?";
}

Objective parse_objective(const std::string& name) {
  if (name == "pong") return Objective::Pong;
  if (name == "min_weight") return Objective::MinWeight;
  if (name == "ferrari_canny") return Objective::FerrariCanny;
  throw InputError("objective: unknown '" + name + "' (expected pong, min_weight or ferrari_canny)");
}

double SupportOptions::min_normal_z(double mu) const {
  const double k = std::sqrt(1 + mu * mu);
  return std::sin(std::asin(margin / k) - std::atan(mu));
}

void SupportOptions::check() const {
  if (!(margin > -1 && margin <= 1))
    throw InputError("support.margin: must be in (-1, 1] (c_i = n_z + mu sqrt(1 - n_z^2) per unit normal force), got " +
                     std::to_string(margin));
}

double support_value(const Eigen::Vector3d& normal_world, double mu) {
  const double nz = std::clamp(normal_world.z(), -1.0, 1.0);
  return nz + mu * std::sqrt(std::max(0.0, 1 - nz * nz));
}

void ProblemOptions::check() const {
  if (!(lbar_min >= 0 && lbar_min < 1)) throw InputError("lbar_min: must be in [0, 1), got " + std::to_string(lbar_min));
  if (!(fingertip_penetration_m >= 0 && fingertip_penetration_m < 0.05))
    throw InputError("fingertip_penetration_m: must be in [0, 0.05) m, got " + std::to_string(fingertip_penetration_m));
  if (!(fd_step > 0 && fd_step < 1e-2)) throw InputError("fd_step: must be in (0, 0.01), got " + std::to_string(fd_step));
  if (!(contact.radius_m > 0)) throw InputError("fingertip radius: must be > 0");
  pyramid.check();
  pong.check();
  min_weight.check();
  contact.sigma.validate();
  support.check();
}

double Evaluation::max_surface_violation() const { return equality.size() ? equality.cwiseAbs().maxCoeff() : 0.0; }
double Evaluation::max_inequality() const { return inequality.size() ? inequality.maxCoeff() : -1e300; }

ContactSet Evaluation::contact_set() const {
  const int n = static_cast<int>(contacts.size());
  ContactSet c;
  c.points.resize(3, n);
  c.normals.resize(3, n);
  c.t1.resize(3, n);
  c.t2.resize(3, n);
  for (int i = 0; i < n; ++i) {
    c.points.col(i) = contacts[i].point;
    c.normals.col(i) = contacts[i].normal;
    c.t1.col(i) = contacts[i].t1;
    c.t2.col(i) = contacts[i].t2;
  }
  return c;
}

Eigen::Matrix2Xd Evaluation::sigmas() const {
  Eigen::Matrix2Xd s(2, contacts.size());
  for (size_t i = 0; i < contacts.size(); ++i) s.col(i) << contacts[i].sigma1, contacts[i].sigma2;
  return s;
}

GraspProblem::GraspProblem(const RobotModel& robot, const surface::ImplicitSurface& surface, const CollisionWorld& world,
                           const Eigen::Isometry3d& T_world_object, const ProblemOptions& options)
    : robot_(robot), surface_(surface), world_(world), T_world_object_(T_world_object), options_(options),
      kin_(robot), pong_(options.pong, options.pyramid) {
  options_.contact.radius_m = robot.fingertip_radius();
  options_.check();
  if (robot.num_fingertips() < 2) throw InputError(robot.name() + ": a grasp needs at least 2 fingertips");
  // The constraint count is fixed by the robot and the world: one entry per report row.
  kin_.update(robot.clamp(robot.home()));
  DistanceOptions d = options_.distance;
  d.gradients = false;
  world_.distances(kin_, d, report_);
  num_support_ = options_.support.enabled ? robot.num_fingertips() : 0;
  num_inequalities_ = 1 + static_cast<int>(report_.object.size() + report_.fingertip.size() + report_.table.size() +
                                           report_.self.size()) + num_support_;
}

void GraspProblem::set_objective(Objective objective) {
  options_.objective = objective;
  cached_ = false;
}

const Evaluation& GraspProblem::evaluate(const Eigen::VectorXd& q, bool gradients) {
  if (q.size() != dof()) throw InputError("q: expected " + std::to_string(dof()) + " values, got " + std::to_string(q.size()));
  if (cached_ && eval_.q == q && (eval_.has_gradients || !gradients)) return eval_;
  ++evaluations_;
  Evaluation& e = eval_;
  e.q = q;
  e.has_gradients = gradients;
  kin_.update(q);

  // Contacts in the object frame (fingertip_contact.h).
  const int nf = robot_.num_fingertips();
  const Eigen::Isometry3d T_ow = T_world_object_.inverse();
  e.contacts.resize(nf);
  e.fingertip_centres_world.resize(nf);
  for (int i = 0; i < nf; ++i) {
    e.fingertip_centres_world[i] = kin_.fingertip_centre(i);
    e.contacts[i] = fingertip_contact(surface_, T_ow * e.fingertip_centres_world[i], options_.contact, gradients);
  }
  if (gradients) e.inequality_jacobian.setZero(num_inequalities_, dof());
  metrics(e, gradients);
  collisions(e, gradients);
  support(e, gradients);
  cached_ = true;
  return e;
}

// Objective and (13c), (13d).
void GraspProblem::metrics(Evaluation& e, bool gradients) {
  const int nf = robot_.num_fingertips(), n = dof();
  const ContactSet cs = e.contact_set();
  const Eigen::Matrix2Xd sig = e.sigmas();
  const Eigen::Matrix3d R = T_world_object_.rotation();

  // dM/dq from per-contact partials: sum_i (R^T J_i)^T dM/dc_i.
  auto to_q = [&](const std::vector<Eigen::Vector3d>& dM_dc, Eigen::Ref<Eigen::VectorXd> out) {
    out.setZero();
    for (int i = 0; i < nf; ++i)
      kin_.add_point_gradient(robot_.fingertip_links()[i], e.fingertip_centres_world[i], R * dM_dc[i], 1.0, out);
  };
  auto contact_partials = [&](const ContactGradient& g, bool with_sigma) {
    std::vector<Eigen::Vector3d> d(nf);
    for (int i = 0; i < nf; ++i)
      d[i] = chain_to_centre(e.contacts[i], g.x.col(i), g.n.col(i), g.t1.col(i), g.t2.col(i),
                             with_sigma ? Eigen::Vector2d(g.sigma.col(i)) : Eigen::Vector2d::Zero());
    return d;
  };

  // (13c): the min-weight metric of the mean grasp.
  const MinWeightResult mw = min_weight(cs, options_.pyramid, options_.min_weight, gradients);
  e.lbar_star = mw.feasible ? mw.lbar_star : -1.0;  // infeasible LP: 0 not even in the affine hull
  e.inequality.resize(num_inequalities_);
  e.inequality[0] = options_.lbar_min - e.lbar_star;
  if (gradients) {
    if (mw.has_gradient) {
      Eigen::VectorXd g(n);
      to_q(contact_partials(mw.gradient, false), g);
      // lbar* = n_w l*: scale the l* gradient.
      e.inequality_jacobian.row(0) = -g.transpose() * static_cast<double>(nf * options_.pyramid.n_s);
    }
  }

  // (13d): s(x_i) = 0.
  e.equality.resize(nf);
  if (gradients) e.equality_jacobian.setZero(nf, n);
  for (int i = 0; i < nf; ++i) {
    e.equality[i] = e.contacts[i].surface_value;
    if (gradients) {
      Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
      kin_.add_point_gradient(robot_.fingertip_links()[i], e.fingertip_centres_world[i],
                              R * e.contacts[i].dvalue.transpose(), 1.0, g);
      e.equality_jacobian.row(i) = g.transpose();
    }
  }

  // (13a)
  const PongResult& pr = pong_.evaluate(cs, sig, gradients && options_.objective == Objective::Pong);
  e.L_fc = pr.L;
  e.pong_status = pr.status;
  e.objective_gradient_valid = true;
  e.objective_note.clear();
  if (gradients) e.objective_gradient.setZero(n);
  switch (options_.objective) {
    case Objective::Pong:
      e.objective = pr.L;
      if (gradients) {
        if (pr.status != PongStatus::Ok) {
          e.objective_gradient_valid = false;
          e.objective_note = pr.reason;
        } else {
          to_q(contact_partials(pr.gradient, true), e.objective_gradient);
          if (!pr.gradient_valid) {
            e.objective_gradient_valid = false;
            e.objective_note = pr.gradient_note;
          }
        }
      }
      break;
    case Objective::MinWeight:
      e.objective = e.lbar_star;
      if (gradients) {
        if (mw.has_gradient) {
          e.objective_gradient = -e.inequality_jacobian.row(0).transpose();
        } else {
          e.objective_gradient_valid = false;
          e.objective_note = mw.reason.empty() ? "min-weight LP degenerate" : mw.reason;
        }
      }
      break;
    case Objective::FerrariCanny:
      ferrari_canny_metric(e, gradients);
      break;
  }
}

// Ferrari-Canny (L1) of the contacts and, by central differences of each fingertip centre, its gradient.
void GraspProblem::ferrari_canny_metric(Evaluation& e, bool gradients) {
  const int nf = robot_.num_fingertips();
  auto fc_of = [&](const std::vector<FingertipContact>& contacts) {
    Evaluation tmp;
    tmp.contacts = contacts;
    ContactSet cs = tmp.contact_set();
    // Ferrari-Canny's pyramid uses a frame per contact; the principal frame is fine (n_s = 4 edges in it).
    return ferrari_canny_l1(cs, options_.pyramid).epsilon;
  };
  e.ferrari_canny = fc_of(e.contacts);
  e.objective = e.ferrari_canny;
  if (!gradients) return;
  const Eigen::Matrix3d R = T_world_object_.rotation();
  const double h = options_.fd_step;
  std::vector<FingertipContact> perturbed = e.contacts;
  for (int i = 0; i < nf; ++i) {
    Eigen::Vector3d d;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d step = Eigen::Vector3d::Zero();
      step[k] = h;
      perturbed[i] = fingertip_contact(surface_, e.contacts[i].centre + step, options_.contact, false);
      const double fp = fc_of(perturbed);
      perturbed[i] = fingertip_contact(surface_, e.contacts[i].centre - step, options_.contact, false);
      const double fm = fc_of(perturbed);
      d[k] = (fp - fm) / (2 * h);
    }
    perturbed[i] = e.contacts[i];
    kin_.add_point_gradient(robot_.fingertip_links()[i], e.fingertip_centres_world[i], R * d, 1.0, e.objective_gradient);
  }
}

// (13e): every collision distance d >= 0 becomes -d <= 0 (fingertips vs pieces: -(d + d_pen) <= 0).
void GraspProblem::collisions(Evaluation& e, bool gradients) {
  DistanceOptions d = options_.distance;
  d.gradients = gradients;
  world_.distances(kin_, d, report_);
  int row = 1;
  const bool names = e.inequality_names.empty();
  if (names) e.inequality_names.push_back("lbar*");
  auto add = [&](const std::vector<BodyDistance>& group, const char* kind, double allowance) {
    for (const BodyDistance& b : group) {
      if (row >= support_begin()) throw NumericalError("collision report grew after the problem was built");
      e.inequality[row] = -(b.distance + allowance);
      if (gradients && b.near && b.gradient.size() == dof()) e.inequality_jacobian.row(row) = -b.gradient.transpose();
      if (names) {
        std::string name = std::string(kind) + ":" + robot_.links()[robot_.shapes()[b.shape].link].name;
        if (std::string(kind) == "self") name += "|" + robot_.links()[robot_.shapes()[b.other].link].name;
        e.inequality_names.push_back(name);
      }
      ++row;
    }
  };
  add(report_.object, "object", 0.0);
  add(report_.fingertip, "fingertip", options_.fingertip_penetration_m);
  add(report_.table, "table", 0.0);
  add(report_.self, "self", 0.0);
  if (row != support_begin()) throw NumericalError("collision report shrank after the problem was built");
}

// The support rows (synthesis_problem.h SupportOptions): z_min - n_iz <= 0, n_i = R nbar_i in the world frame.
void GraspProblem::support(Evaluation& e, bool gradients) {
  const int nf = robot_.num_fingertips();
  const Eigen::Matrix3d R = T_world_object_.rotation();
  const double mu = options_.pyramid.mu;
  e.support.resize(nf);
  for (int i = 0; i < nf; ++i) e.support[i] = support_value(R * e.contacts[i].normal, mu);
  if (!options_.support.enabled) return;
  const bool names = static_cast<int>(e.inequality_names.size()) < num_inequalities_;
  const double z_min = options_.support.min_normal_z(mu);
  const Eigen::Vector3d up_object = R.transpose() * Eigen::Vector3d::UnitZ();  // world z in the object frame
  for (int i = 0; i < nf; ++i) {
    const int row = support_begin() + i;
    e.inequality[row] = z_min - up_object.dot(e.contacts[i].normal);
    if (gradients) {
      // d n_z / dc = up^T dnbar/dc (object-frame centre), to q through the fingertip point Jacobian.
      const Eigen::Vector3d dnz_dc = e.contacts[i].dnormal.transpose() * up_object;
      Eigen::VectorXd g = Eigen::VectorXd::Zero(dof());
      kin_.add_point_gradient(robot_.fingertip_links()[i], e.fingertip_centres_world[i], R * dnz_dc, 1.0, g);
      e.inequality_jacobian.row(row) = -g.transpose();
    }
    if (names) e.inequality_names.push_back("support:" + robot_.links()[robot_.fingertip_links()[i]].name);
  }
}

}  // namespace pong::grasp
