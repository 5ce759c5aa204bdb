// Times in C++ the Pinocchio calls of scripts/pin_bench.py (no Python-binding overhead), for
// the `## Robot dynamics` section of results/bench.md. Built and run by scripts/bench_dynamics.sh against the headers and
// libraries of the `pin` wheel, plus Debian's libeigen3-dev.
//
// Usage: pin_bench_cpp URDF STATE_FILE [NUMBER REPEAT]
//   STATE_FILE: three lines, q (nq numbers), v (nv), a (nv), as written by pin_bench.py.
// Prints JSON {"ops": {id: {"median_ns": .., "min_ns": ..}}} on stdout.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

namespace {

Eigen::VectorXd read_line(std::ifstream &in, long size) {
  std::string line;
  std::getline(in, line);
  std::istringstream s(line);
  Eigen::VectorXd out(size);
  for (long i = 0; i < size; ++i) s >> out[i];
  if (!s) throw std::runtime_error("state file: short line");
  return out;
}

std::pair<double, double> time_call(const std::function<void()> &fn, int number, int repeat) {
  fn();  // warm up
  std::vector<double> per_call;
  for (int r = 0; r < repeat; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < number; ++i) fn();
    auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / number);
  }
  std::sort(per_call.begin(), per_call.end());
  double median = per_call.size() % 2
                      ? per_call[per_call.size() / 2]
                      : 0.5 * (per_call[per_call.size() / 2 - 1] + per_call[per_call.size() / 2]);
  return {median, per_call.front()};
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s URDF STATE_FILE [NUMBER REPEAT]\n", argv[0]);
    return 2;
  }
  const int number = argc > 3 ? std::atoi(argv[3]) : 20000;
  const int repeat = argc > 4 ? std::atoi(argv[4]) : 30;
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[1], pinocchio::JointModelFreeFlyer(), model);
  pinocchio::Data data(model);
  std::ifstream in(argv[2]);
  const Eigen::VectorXd q = read_line(in, model.nq);
  const Eigen::VectorXd v = read_line(in, model.nv);
  const Eigen::VectorXd a = read_line(in, model.nv);

  const char *frames[] = {"LEFT_PALM", "RIGHT_PALM", "LEFT_SOLE", "RIGHT_SOLE", "CHEST",
                          "HEAD_CAMERA"};
  std::vector<pinocchio::FrameIndex> fids;
  for (const char *f : frames) fids.push_back(model.getFrameId(f, pinocchio::BODY));
  pinocchio::Data::Matrix6x jac = pinocchio::Data::Matrix6x::Zero(6, model.nv);

  std::vector<std::pair<std::string, std::function<void()>>> ops = {
      {"fk", [&] { pinocchio::framesForwardKinematics(model, data, q); }},
      {"frame_jacobians",
       [&] {
         pinocchio::computeJointJacobians(model, data, q);
         for (auto fid : fids) {
           jac.setZero();  // getFrameJacobian only writes the supporting columns
           pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, jac);
         }
       }},
      {"crba", [&] { pinocchio::crba(model, data, q); }},
      {"rnea", [&] { pinocchio::rnea(model, data, q, v, a); }},
      {"centroidal", [&] { pinocchio::dccrba(model, data, q, v); }},
  };
  std::printf("{\"number\": %d, \"repeat\": %d, \"ops\": {", number, repeat);
  for (size_t i = 0; i < ops.size(); ++i) {
    auto [median, minimum] = time_call(ops[i].second, number, repeat);
    std::printf("%s\"%s\": {\"median_ns\": %.2f, \"min_ns\": %.2f}", i ? ", " : "",
                ops[i].first.c_str(), median, minimum);
  }
  std::printf("}}\n");
  return 0;
}
