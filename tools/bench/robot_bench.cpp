// Robot model benchmarks. The synthesis hot loop calls update + ~24 point Jacobians per iteration and
// one distance query (budget ~20 us for the kinematics): these measure our tree code against KDL on the
// same model, the collision query for the free hand near a 16-piece object, and fingertip IK.
#include <benchmark/benchmark.h>

#include <kdl/jntarray.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treejnttojacsolver.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <random>

#include "grasp/collision.h"
#include "grasp/ik.h"

namespace pong::grasp {
namespace {

const RobotModel& arm_hand() {
  static const RobotModel m = RobotModel::load(default_urdf());
  return m;
}
const RobotModel& free_hand() {
  static const RobotModel m = RobotModel::load(default_hand_urdf(), RobotConfig::defaults(), RobotMode::FreeHand);
  return m;
}

void BM_Fk_Ours(benchmark::State& st) {
  const RobotModel& m = arm_hand();
  Kinematics kin(m);
  Eigen::VectorXd q = m.home();
  for (auto _ : st) {
    q[0] += 1e-9;
    kin.update(q);
    benchmark::DoNotOptimize(kin.fingertip_centre(0));
  }
}
BENCHMARK(BM_Fk_Ours);

// update + 24 point Jacobians (6 points on each of the 4 distal links): the synthesis iteration.
void BM_FkAnd24Jacobians_Ours(benchmark::State& st) {
  const RobotModel& m = arm_hand();
  Kinematics kin(m);
  Eigen::VectorXd q = m.home();
  Eigen::Matrix3Xd J;
  for (auto _ : st) {
    q[0] += 1e-9;
    kin.update(q);
    for (int i = 0; i < 4; ++i) {
      const int link = m.shapes()[m.fingertip_shapes()[i]].link;
      for (int k = 0; k < 6; ++k) {
        kin.point_jacobian(link, kin.fingertip_centre(i), J);
        benchmark::DoNotOptimize(J.data());
      }
    }
  }
}
BENCHMARK(BM_FkAnd24Jacobians_Ours);

struct KdlSetup {
  KDL::Tree tree;
  std::vector<std::string> tips;
  std::vector<int> index;  // our joint k -> KDL q_nr
  KdlSetup() {
    kdl_parser::treeFromFile(default_urdf().string(), tree);
    const RobotModel& m = arm_hand();
    std::map<std::string, int> by_name;
    for (const auto& [name, el] : tree.getSegments())
      if (GetTreeElementSegment(el).getJoint().getType() != KDL::Joint::None)
        by_name[GetTreeElementSegment(el).getJoint().getName()] = GetTreeElementQNr(el);
    for (const auto& j : m.joint_names()) index.push_back(by_name.at(j));
    for (int s : m.fingertip_shapes()) tips.push_back(m.links()[m.shapes()[s].link].name);
  }
};

// KDL's equivalent: FK of the 4 tips + 24 tip Jacobians (KDL recomputes the chain per call).
void BM_FkAnd24Jacobians_Kdl(benchmark::State& st) {
  static KdlSetup k;
  KDL::TreeFkSolverPos_recursive fk(k.tree);
  KDL::TreeJntToJacSolver jac(k.tree);
  KDL::JntArray q(k.tree.getNrOfJoints());
  const Eigen::VectorXd home = arm_hand().home();
  for (size_t j = 0; j < k.index.size(); ++j) q(k.index[j]) = home[j];
  KDL::Jacobian J(k.tree.getNrOfJoints());
  KDL::Frame F;
  for (auto _ : st) {
    q(0) += 1e-9;
    for (const auto& tip : k.tips) {
      fk.JntToCart(q, F, tip);
      for (int r = 0; r < 6; ++r) {
        jac.JntToJac(q, J, tip);
        benchmark::DoNotOptimize(J.data.data());
      }
    }
  }
}
BENCHMARK(BM_FkAnd24Jacobians_Kdl);

TriangleMesh box_piece(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half) {
  TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.vertices.row(i) = (pose * Eigen::Vector3d(i & 1 ? half.x() : -half.x(), i & 2 ? half.y() : -half.y(),
                                                i & 4 ? half.z() : -half.z())).transpose();
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.faces.resize(12, 3);
  for (int i = 0; i < 12; ++i) m.faces.row(i) << f[i][0], f[i][1], f[i][2];
  return m;
}

// The free hand in its preshape around an object of 16 convex pieces (a 4 x 4 stack of slightly
// rotated 2 cm blocks in front of the palm) over the table: object, fingertip, table and self groups.
void BM_Distances_FreeHand16Pieces(benchmark::State& st) {
  const RobotModel& m = free_hand();
  Kinematics kin(m);
  kin.update(m.preshape());
  CollisionWorld world(m);
  std::vector<TriangleMesh> pieces;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
      p.linear() = so3_exp(Eigen::Vector3d(u(rng), u(rng), u(rng)));
      p.translation() = Eigen::Vector3d(0, (i - 1.5) * 0.022, (j - 1.5) * 0.022);
      pieces.push_back(box_piece(p, Eigen::Vector3d(0.012, 0.011, 0.011)));
    }
  world.set_object(pieces, Eigen::Isometry3d(Eigen::Translation3d(0.075, 0, 0.08)));
  world.set_table({1, 2, 0.1}, Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.15)));
  DistanceOptions o;
  o.gradients = st.range(0) != 0;
  o.self = st.range(1) != 0;
  DistanceReport r;
  Eigen::VectorXd q = m.preshape();
  for (auto _ : st) {
    q[0] += 1e-9;
    kin.update(q);
    world.distances(kin, o, r);
    benchmark::DoNotOptimize(r.object.data());
  }
  int near = 0;
  for (const auto* g : {&r.object, &r.fingertip, &r.table, &r.self})
    for (const auto& d : *g) near += d.near;
  st.counters["near_pairs"] = near;
  st.counters["self_pairs"] = static_cast<double>(r.self.size());
}
// Args: gradients on/off, self-collision pairs on/off.
BENCHMARK(BM_Distances_FreeHand16Pieces)->Args({0, 1})->Args({1, 1})->Args({1, 0});

void BM_FingertipIk_Hand(benchmark::State& st) {
  const RobotModel& m = free_hand();
  Kinematics kin(m);
  std::mt19937_64 rng(2);
  std::vector<Eigen::Matrix3Xd> targets;
  for (int t = 0; t < 16; ++t) {
    Eigen::VectorXd q = m.preshape();
    for (int k = 6; k < m.dof(); ++k)
      q[k] = std::uniform_real_distribution<double>(m.lower()[k], m.upper()[k])(rng);
    kin.update(q);
    Eigen::Matrix3Xd tg(3, 4);
    for (int i = 0; i < 4; ++i) tg.col(i) = kin.fingertip_centre(i);
    targets.push_back(tg);
  }
  IkOptions o;
  o.fix_palm = true;
  size_t t = 0;
  int converged = 0, total = 0;
  for (auto _ : st) {
    const IkResult r = solve_fingertip_ik(kin, targets[t++ % targets.size()], m.preshape(), o);
    converged += r.converged;
    ++total;
  }
  st.counters["converged_fraction"] = total ? double(converged) / total : 0;
}
BENCHMARK(BM_FingertipIk_Hand);

}  // namespace
}  // namespace pong::grasp

BENCHMARK_MAIN();
