// Collision distances: FCL signed distances against analytic references (sphere-box, box-box), the
// CollisionWorld groups, margins, cutoff, gradients against central finite differences, bad input.
#include <gtest/gtest.h>

#include <random>

#include "datasets/core/error.h"
#include "grasp/collision.h"

namespace pong::grasp {
namespace {

CollisionShape box(double x, double y, double z) {
  CollisionShape s;
  s.type = ShapeType::Box;
  s.size = {x, y, z};
  return s;
}
CollisionShape sphere(double r) {
  CollisionShape s;
  s.type = ShapeType::Sphere;
  s.size = {r, 0, 0};
  return s;
}

// Signed distance from a point to an axis-aligned box centred at 0 with half extents h.
double point_box_sd(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  const Eigen::Vector3d q = p.cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

TEST(RobotCollision, SphereBoxMatchesAnalytic) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.08, 0.08);
  const Eigen::Vector3d size(0.1, 0.06, 0.04);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d c(u(rng), u(rng), u(rng));
    const double r = 0.012;
    const double expected = point_box_sd(c, size / 2) - r;
    const auto d = primitive_distance(sphere(r), Eigen::Isometry3d(Eigen::Translation3d(c)), box(size[0], size[1], size[2]),
                                      Eigen::Isometry3d::Identity());
    EXPECT_NEAR(d.distance, expected, 1e-6) << c.transpose();
    if (expected > 1e-4) {  // separated: witnesses are the closest points
      EXPECT_NEAR((d.point_a - d.point_b).norm(), expected, 1e-6);
      EXPECT_NEAR(point_box_sd(d.point_b, size / 2), 0, 1e-6);
    }
  }
}

TEST(RobotCollision, BoxBoxMatchesAnalytic) {
  const CollisionShape a = box(0.1, 0.1, 0.1), b = box(0.04, 0.2, 0.06);
  // Axis-aligned, offset along x: gap (positive) or overlap (negative, smallest-penetration axis is x).
  for (double gap : {0.03, 0.005, -0.004, -0.01}) {
    const double x = 0.05 + 0.02 + gap;
    const auto d = primitive_distance(a, Eigen::Isometry3d::Identity(), b, Eigen::Isometry3d(Eigen::Translation3d(x, 0.01, 0)));
    EXPECT_NEAR(d.distance, gap, 1e-6) << gap;
  }
  // A cube rotated 45 deg about z and y-offset so that an edge points at b's face: distance along x is
  // x - 0.02 - 0.05 sqrt(2).
  Eigen::Isometry3d ta = Eigen::Isometry3d::Identity();
  ta.linear() = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (double x : {0.12, 0.095, 0.085}) {
    const auto d = primitive_distance(a, ta, b, Eigen::Isometry3d(Eigen::Translation3d(x, 0, 0)));
    EXPECT_NEAR(d.distance, x - 0.02 - 0.05 * std::sqrt(2.0), 1e-6) << x;
  }
}

TriangleMesh cube_mesh(const Eigen::Vector3d& centre, double half) {
  TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.vertices.row(i) = (centre + half * Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1)).transpose();
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.faces.resize(12, 3);
  for (int i = 0; i < 12; ++i) m.faces.row(i) << f[i][0], f[i][1], f[i][2];
  return m;
}

struct Scene {
  RobotModel model = RobotModel::load(default_hand_urdf(), RobotConfig::defaults(), RobotMode::FreeHand);
  Kinematics kin{model};
  CollisionWorld world{model};
};

TEST(RobotCollision, FingertipAndTableDistances) {
  Scene s;
  Eigen::VectorXd q = s.model.home();
  s.kin.update(q);
  const Eigen::Vector3d tip = s.kin.fingertip_centre(1);
  // A cube piece beside the middle fingertip (in +x, the flexion side), the object frame translated.
  const Eigen::Isometry3d obj(Eigen::Translation3d(0.01, 0.02, -0.03));
  const Eigen::Vector3d centre_world = tip + Eigen::Vector3d(0.03, 0, 0);
  s.world.set_object({cube_mesh(obj.inverse() * centre_world, 0.01)}, obj);
  Eigen::Isometry3d table = Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.5));
  s.world.set_table({1, 2, 0.1}, table);  // top at z = -0.45
  DistanceOptions o;
  o.cutoff = 1.0;
  const DistanceReport r = s.world.distances(s.kin, o);
  ASSERT_EQ(r.fingertip.size(), 4u);
  // Middle tip: sphere r = 0.012 vs the cube: 0.03 - 0.01 - 0.012; margin 0 for tips.
  EXPECT_NEAR(r.fingertip[1].distance, 0.03 - 0.01 - 0.012, 1e-6);
  EXPECT_NEAR((r.fingertip[1].normal - Eigen::Vector3d(-1, 0, 0)).norm(), 0, 1e-6);
  EXPECT_TRUE(r.fingertip[1].near);
  for (const auto& d : r.table) {
    if (!s.model.shapes()[d.shape].fingertip) continue;
    const Eigen::Vector3d c = s.kin.shape_pose(d.shape).translation();
    EXPECT_NEAR(d.distance, c.z() + 0.45 - 0.012, 1e-6);
    EXPECT_NEAR(d.gradient[2], 1.0, 1e-9);  // d distance / d t_z
  }
  // Cutoff: a far object and table give +cutoff, not evaluated.
  s.world.set_object_pose(Eigen::Isometry3d(Eigen::Translation3d(5, 0, 0)) * obj);
  o.cutoff = 0.05;
  const DistanceReport far = s.world.distances(s.kin, o);
  for (const auto& d : far.fingertip) {
    EXPECT_FALSE(d.near);
    EXPECT_EQ(d.distance, 0.05);
  }
  EXPECT_EQ(far.min_table(), 0.05);
}

TEST(RobotCollision, PenetrationIsNegativeWithMargin) {
  Scene s;
  s.kin.update(s.model.home());
  const int palm = s.model.hand_root();
  // A cube penetrating the palm's back (-x face of the palm box at x = -0.0297) by 4 mm.
  const Eigen::Vector3d c = s.kin.link_pose(palm) * Eigen::Vector3d(-0.0297 - 0.02 + 0.004, 0, -0.05);
  s.world.set_object({cube_mesh(c, 0.02)});
  const DistanceReport r = s.world.distances(s.kin, {});
  double palm_d = 1;
  for (const auto& d : r.object)
    if (s.model.shapes()[d.shape].link == palm) palm_d = d.distance;
  EXPECT_NEAR(palm_d, -0.004 - 0.01, 1e-6);  // palm margin 1 cm
}

// d distance / dq against central differences for every evaluated body (object, table, self).
TEST(RobotCollision, GradientsMatchFiniteDifferences) {
  Scene s;
  std::mt19937_64 rng(5);
  // A generic configuration (the preshape is symmetric: parallel link faces make witness points
  // non-unique and the distance non-differentiable there).
  Eigen::VectorXd q = s.model.preshape();
  std::uniform_real_distribution<double> noise(-0.15, 0.15);
  for (int k = 6; k < s.model.dof(); ++k) q[k] += noise(rng);
  q = s.model.clamp(q);
  q.segment<3>(3) = Eigen::Vector3d(0.1, -0.2, 0.15);
  s.kin.update(q);
  // Object: a tilted cube in front of the palm, between the fingers.
  Eigen::Isometry3d obj = Eigen::Isometry3d::Identity();
  obj.linear() = so3_exp(Eigen::Vector3d(0.3, 0.2, -0.4));
  obj.translation() = s.kin.palm_pose() * Eigen::Vector3d(0.06, 0.0, 0.07);
  s.world.set_object({cube_mesh(Eigen::Vector3d::Zero(), 0.025), cube_mesh(Eigen::Vector3d(0, 0, 0.05), 0.02)}, obj);
  s.world.set_table({1, 2, 0.1}, Eigen::Isometry3d(Eigen::Translation3d(0, 0, s.kin.palm_pose().translation().z() - 0.2)));
  DistanceOptions o;
  o.cutoff = 0.1;
  const DistanceReport r = s.world.distances(s.kin, o);
  Kinematics k2(s.model);
  const double h = 1e-6;
  int checked = 0;
  auto group_value = [&](const DistanceReport& rep, int g, size_t i) {
    const auto& v = g == 0 ? rep.object : g == 1 ? rep.fingertip : g == 2 ? rep.table : rep.self;
    return v[i].distance;
  };
  for (int g = 0; g < 4; ++g) {
    const auto& v = g == 0 ? r.object : g == 1 ? r.fingertip : g == 2 ? r.table : r.self;
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].near || v[i].distance > 0.08) continue;
      Eigen::VectorXd fd(s.model.dof());
      for (int k = 0; k < s.model.dof(); ++k) {
        Eigen::VectorXd qp = q, qm = q;
        qp[k] += h;
        qm[k] -= h;
        k2.update(qp);
        const double dp = group_value(s.world.distances(k2, o), g, i);
        k2.update(qm);
        const double dm = group_value(s.world.distances(k2, o), g, i);
        fd[k] = (dp - dm) / (2 * h);
      }
      EXPECT_LT((fd - v[i].gradient).norm(), 1e-3 * std::max(1.0, fd.norm()))
          << "group " << g << " body " << i << " shape " << v[i].shape << "\nfd " << fd.transpose() << "\nan "
          << v[i].gradient.transpose();
      ++checked;
    }
  }
  EXPECT_GT(checked, 10);
}

// The separating-axis broad phase (DistanceOptions::box_bounds) only keeps pairs from the narrow
// phase whose distance is surely above the cutoff or a nearer piece's: the distances are those of the
// bounding-sphere broad phase, on random hand configurations around a 4-piece object and the table.
TEST(RobotCollision, BoxBoundsKeepTheDistances) {
  Scene s;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> noise(-0.3, 0.3), unit(-1, 1);
  s.kin.update(s.model.preshape());
  Eigen::Isometry3d obj = Eigen::Isometry3d::Identity();
  obj.linear() = so3_exp(Eigen::Vector3d(0.2, -0.3, 0.5));
  obj.translation() = s.kin.palm_pose() * Eigen::Vector3d(0.05, 0.0, 0.08);
  s.world.set_object({cube_mesh(Eigen::Vector3d::Zero(), 0.02), cube_mesh(Eigen::Vector3d(0.045, 0, 0), 0.02),
                      cube_mesh(Eigen::Vector3d(0, 0.05, 0.01), 0.015), cube_mesh(Eigen::Vector3d(0, 0, 0.06), 0.025)},
                     obj);
  s.world.set_table({1, 2, 0.1}, Eigen::Isometry3d(Eigen::Translation3d(0, 0, s.kin.palm_pose().translation().z() - 0.15)));
  DistanceOptions box, sphere;
  sphere.box_bounds = false;
  int near = 0, compared = 0, penetrating = 0, differ = 0;
  // The distances are signed distance minus margin; in contact when signed distance < 0.
  auto margin_of = [&](const BodyDistance& d, const char* group) {
    return std::string(group) == "self" ? sphere.self_margin : s.model.shapes()[d.shape].margin;
  };
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd q = s.model.preshape();
    for (int k = 6; k < s.model.dof(); ++k) q[k] += noise(rng);
    q.segment<3>(0) += 0.3 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    q.segment<3>(3) += 0.04 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    s.kin.update(s.model.clamp(q));
    const DistanceReport a = s.world.distances(s.kin, box), b = s.world.distances(s.kin, sphere);
    auto same = [&](const std::vector<BodyDistance>& x, const std::vector<BodyDistance>& y, const char* group) {
      ASSERT_EQ(x.size(), y.size()) << group;
      for (size_t i = 0; i < x.size(); ++i) {
        ++compared;
        near += y[i].near;
        EXPECT_EQ(x[i].near, y[i].near) << group << " " << i << " trial " << trial;
        if (y[i].distance + margin_of(y[i], group) >= 0) {
          // Separated: the narrow phase's distances are exact, so are the minima.
          EXPECT_NEAR(x[i].distance, y[i].distance, 1e-9) << group << " " << i << " trial " << trial;
        } else {
          // In contact the narrow phase is a conservative estimate (a separating-axis depth): every piece
          // that may touch is evaluated (its bound <= 0), so the minimum is <= the spheres' one, whose
          // broad phase can skip a touching piece with a deeper estimate.
          ++penetrating;
          differ += x[i].distance != y[i].distance;
          EXPECT_LE(x[i].distance, y[i].distance + 1e-12) << group << " " << i << " trial " << trial;
          EXPECT_LT(x[i].distance + margin_of(x[i], group), 0.0) << group << " " << i << " trial " << trial;
        }
      }
    };
    same(a.object, b.object, "object");
    same(a.fingertip, b.fingertip, "fingertip");
    same(a.table, b.table, "table");
    same(a.self, b.self, "self");
  }
  EXPECT_GT(near, compared / 20);  // the configurations do bring bodies within the cutoff
  EXPECT_GT(penetrating, 100);   // and into contact (1199 of 45400 pairs, 1 estimate differing, when written)
  EXPECT_LT(differ, penetrating / 20);
}

TEST(RobotCollision, NoSelfCollisionAtHomeAndPreshape) {
  const RobotModel m = RobotModel::load(default_urdf(), RobotConfig::defaults());
  Kinematics kin(m);
  CollisionWorld world(m);
  for (const Eigen::VectorXd& q : {m.home(), m.preshape()}) {
    kin.update(q);
    const DistanceReport r = world.distances(kin, {});
    for (const auto& d : r.self)
      EXPECT_GT(d.distance, 0) << m.links()[m.shapes()[d.shape].link].name << " vs "
                               << m.links()[m.shapes()[d.other].link].name;
    // Self distances agree with the primitive query.
    for (const auto& d : r.self)
      if (d.near) {
        const auto p = primitive_distance(m.shapes()[d.shape], kin.shape_pose(d.shape), m.shapes()[d.other],
                                          kin.shape_pose(d.other));
        EXPECT_NEAR(d.distance, p.distance - 0.002, 1e-9);
      }
  }
}

// The degenerate case that made libccd's GJK alone over-estimate: index and ring base boxes parallel.
TEST(RobotCollision, ParallelBoxesAreNotOverestimated) {
  const RobotModel m = RobotModel::load(default_hand_urdf(), RobotConfig::defaults(), RobotMode::FreeHand);
  Kinematics kin(m);
  Eigen::VectorXd q = m.preshape();
  q.segment<3>(3) = Eigen::Vector3d(0.1, -0.2, 0.15);
  const int a = m.links()[m.link_index("link_0.0")].shapes[0], b = m.links()[m.link_index("link_8.0")].shapes[0];
  double d[2];
  for (int k = 0; k < 2; ++k) {
    Eigen::VectorXd q2 = q;
    q2[m.joint_index("joint_0.0")] += k * 1e-4;  // a tiny rotation breaks the parallelism
    kin.update(q2);
    d[k] = primitive_distance(m.shapes()[a], kin.shape_pose(a), m.shapes()[b], kin.shape_pose(b)).distance;
  }
  EXPECT_NEAR(d[0], d[1], 1e-5);
}

TEST(RobotCollision, BadInput) {
  Scene s;
  TriangleMesh m = cube_mesh(Eigen::Vector3d::Zero(), 0.01);
  m.faces(3, 1) = 99;
  EXPECT_THROW(s.world.set_object({m}), InputError);
  TriangleMesh n = cube_mesh(Eigen::Vector3d::Zero(), 0.01);
  n.vertices(2, 0) = std::nan("");
  EXPECT_THROW(s.world.set_object({n}), InputError);
  EXPECT_THROW(s.world.set_table({1, 0, 1}, Eigen::Isometry3d::Identity()), InputError);
  const RobotModel other = RobotModel::load(default_hand_urdf());
  Kinematics k(other);
  EXPECT_THROW(s.world.distances(k, {}), InputError);
}

}  // namespace
}  // namespace pong::grasp
