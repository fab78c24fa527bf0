// Pinocchio's rigid-body algorithms timed from C++ (no Python in the loop),
// built by tools/perf_multibody.py against the PyPI `pin` wheel's headers and
// libraries (its precompiled instantiations: the Pinocchio users install).
// Usage: pinocchio_timings URDF [--free-flyer] [--batches B] [--calls N]
// Prints one JSON object: microseconds per call, the median over B batches
// of N calls, for each algorithm, at the state of benches/multibody_robots.rs.
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  bool ff = false;
  int batches = 30, calls = 200;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--free-flyer")) ff = true;
    if (!std::strcmp(argv[i], "--batches") && i + 1 < argc) batches = std::atoi(argv[++i]);
    if (!std::strcmp(argv[i], "--calls") && i + 1 < argc) calls = std::atoi(argv[++i]);
  }
  pinocchio::Model m;
  if (ff)
    pinocchio::urdf::buildModel(argv[1], pinocchio::JointModelFreeFlyer(), m);
  else
    pinocchio::urdf::buildModel(argv[1], m);
  pinocchio::Data d(m);
  Eigen::VectorXd dq(m.nv), v(m.nv), a(m.nv);
  for (int i = 0; i < m.nv; ++i) {
    dq[i] = 0.5 * std::sin(0.37 * i);
    v[i] = std::cos(0.71 * i);
    a[i] = std::sin(1.3 * i);
  }
  const Eigen::VectorXd q = pinocchio::integrate(m, pinocchio::neutral(m), dq);
  std::vector<std::pair<std::string, std::function<void()>>> algos = {
      {"rnea", [&] { pinocchio::rnea(m, d, q, v, a); }},
      {"crba", [&] { pinocchio::crba(m, d, q); }},
      {"aba", [&] { pinocchio::aba(m, d, q, v, a); }},
      {"rnea_derivatives", [&] { pinocchio::computeRNEADerivatives(m, d, q, v, a); }},
      {"aba_derivatives", [&] { pinocchio::computeABADerivatives(m, d, q, v, a); }},
      {"fk_and_frames", [&] { pinocchio::framesForwardKinematics(m, d, q); }},
      {"joint_jacobians", [&] { pinocchio::computeJointJacobians(m, d, q); }},
  };
  std::printf("{\"nv\": %d", m.nv);
  for (auto& [name, f] : algos) {
    for (int k = 0; k < calls; ++k) f();  // warm
    std::vector<double> t;
    for (int b = 0; b < batches; ++b) {
      auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < calls; ++k) f();
      t.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / calls);
    }
    std::sort(t.begin(), t.end());
    std::printf(", \"%s\": %.4f", name.c_str(), t[t.size() / 2]);
  }
  std::printf("}\n");
  return 0;
}
