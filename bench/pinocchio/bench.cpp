// Pinocchio's side of bench/pinocchio (run.sh): the Panda of models/panda_car.json or the UR5
// of models/ur5_car.json on a planar root joint at the model file's mount, joints off the
// root-to-tool chain (the Panda's fingers) locked by buildReducedModel. For each configuration
// (nmm's order: the arm joints, x, y, theta, phi) one call computes what nmm's
// `velocity_terms` returns: the tool's pose and its world-aligned 6 x n arm Jacobian
// (computeJointJacobians + getFrameJacobian), and, "with conversion", the rotation vector of
// the orientation (log3) and the base's column J_p G_p of the front-drive car.
//
//   bench ROBOT URDF values FILE   one line per configuration of FILE: f (6), J_m (6 x n, row
//                                  by row), J_p G_p (6), to compare with nmm's
//   bench ROBOT URDF time N        median ns per call over 41 rounds of N calls, both forms
//   bench ROBOT URDF calls N FORM  N calls of one form (bare | converted), for callgrind
//
// ROBOT is `panda` (tool panda_hand_tcp, 7 joints) or `ur5` (tool ee_link, 6 joints).
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/multibody/joint.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/spatial.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace pin = pinocchio;

// Both model files: the car's wheelbase l and the mount (mount_x, 0, mount_z).
constexpr double WHEELBASE = 0.9;

struct Robot {
  pin::Model model;
  pin::Data data;
  pin::FrameIndex tip;
  int arm;  // arm joints
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
};

static Robot build(const std::string& name, const std::string& urdf) {
  const std::string tip_name = name == "ur5" ? "ee_link" : "panda_hand_tcp";
  pin::Model arm;
  pin::urdf::buildModel(urdf, arm);
  const pin::FrameIndex tip = arm.getFrameId(tip_name);
  const auto& chain = arm.supports[arm.frames[tip].parentJoint];
  std::vector<pin::JointIndex> locked;
  for (pin::JointIndex j = 1; j < (pin::JointIndex)arm.njoints; ++j)
    if (std::find(chain.begin(), chain.end(), j) == chain.end()) locked.push_back(j);
  const pin::Model reduced = pin::buildReducedModel(arm, locked, pin::neutral(arm));

  pin::Model base;
  const pin::JointIndex planar = base.addJoint(0, pin::JointModelPlanar(), pin::SE3::Identity(), "mobile_base_joint");
  base.addJointFrame(planar);
  const pin::FrameIndex body = base.addBodyFrame("mobile_base", planar);
  const pin::SE3 mount(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.3, 0.0, 0.45));
  Robot r{pin::Model(), pin::Data(), 0, reduced.nv, {}};
  pin::appendModel(base, reduced, body, mount, r.model);
  r.data = pin::Data(r.model);
  r.tip = r.model.getFrameId(tip_name);
  r.J = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, r.model.nv);
  return r;
}

// Pinocchio's q: planar (x, y, cos theta, sin theta), then the arm.
static Eigen::VectorXd pin_q(const Robot& r, const std::vector<double>& q) {
  Eigen::VectorXd out(r.model.nq);
  const int n = r.arm;
  out << q[n], q[n + 1], std::cos(q[n + 2]), std::sin(q[n + 2]), Eigen::Map<const Eigen::VectorXd>(q.data(), n);
  return out;
}

// The bare form: pose and world-aligned Jacobian, as Pinocchio computes them.
static void bare(Robot& r, const Eigen::VectorXd& q) {
  pin::computeJointJacobians(r.model, r.data, q);
  pin::getFrameJacobian(r.model, r.data, r.tip, pin::LOCAL_WORLD_ALIGNED, r.J);
}

struct Out {
  Eigen::Matrix<double, 6, 1> f;
  Eigen::Matrix<double, 6, 1> jpgp;
};

// With the conversion to nmm's outputs: position and rotation vector, and the base column
// J_p G_p (the planar joint's velocity is in the base's own axes: (v cos phi, 0, v sin phi / l)).
static Out converted(Robot& r, const Eigen::VectorXd& q, double phi) {
  bare(r, q);
  const pin::SE3& pose = r.data.oMf[r.tip];
  Out o;
  o.f.head<3>() = pose.translation();
  o.f.tail<3>() = pin::log3(pose.rotation());
  o.jpgp = r.J.col(0) * std::cos(phi) + r.J.col(2) * (std::sin(phi) / WHEELBASE);
  return o;
}

static std::vector<std::vector<double>> configurations(const char* file, int nq) {
  std::ifstream in(file);
  std::vector<std::vector<double>> out;
  std::vector<double> row;
  double v;
  while (in >> v) {
    row.push_back(v);
    if ((int)row.size() == nq) out.push_back(row), row.clear();
  }
  return out;
}

// The same 64 configurations as nmm's side: a xorshift stream in [-1, 1].
static std::vector<std::vector<double>> random_configurations(int nq) {
  uint64_t s = 0x2545f4914f6cdd1dull;
  std::vector<std::vector<double>> out(64, std::vector<double>(nq));
  for (auto& q : out)
    for (auto& x : q) {
      s ^= s << 13, s ^= s >> 7, s ^= s << 17;
      x = (double)(s >> 11) / (double)(1ull << 53) * 2.0 - 1.0;
    }
  return out;
}

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: bench panda|ur5 URDF values FILE | time N | calls N bare|converted\n");
    return 2;
  }
  Robot r = build(argv[1], argv[2]);
  const int arm = r.arm, nq = arm + 4;
  const std::string mode = argv[3];
  if (mode == "values") {
    for (const auto& q : configurations(argv[4], nq)) {
      const Out o = converted(r, pin_q(r, q), q[arm + 3]);
      for (int i = 0; i < 6; ++i) std::printf("%.17g ", o.f[i]);
      // Pinocchio's velocity order: planar (3), then the arm.
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < arm; ++j) std::printf("%.17g ", r.J(i, 3 + j));
      for (int i = 0; i < 6; ++i) std::printf("%.17g ", o.jpgp[i]);
      std::printf("\n");
    }
    return 0;
  }
  const long n = std::atol(argv[4]);
  const auto qs = random_configurations(nq);
  std::vector<Eigen::VectorXd> pq;
  for (const auto& q : qs) pq.push_back(pin_q(r, q));
  volatile double sink = 0;
  auto run_bare = [&](long calls) {
    for (long k = 0; k < calls; ++k) {
      bare(r, pq[k & 63]);
      sink = sink + r.J(0, 3);
    }
  };
  auto run_converted = [&](long calls) {
    for (long k = 0; k < calls; ++k) {
      const Out o = converted(r, pq[k & 63], qs[k & 63][arm + 3]);
      sink = sink + o.f[3] + o.jpgp[0];
    }
  };
  if (mode == "calls") {
    if (argc < 6) return std::fprintf(stderr, "calls N bare|converted\n"), 2;
    if (std::string(argv[5]) == "bare") run_bare(n); else run_converted(n);
    return 0;
  }
  auto ns = [&](auto& f) {
    std::vector<double> t;
    f(n);
    for (int round = 0; round < 41; ++round) {
      const auto start = std::chrono::steady_clock::now();
      f(n);
      t.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count() / n);
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  std::printf("pinocchio bare %.1f ns\npinocchio converted %.1f ns\n", ns(run_bare), ns(run_converted));
  return 0;
}
