// The problem file native.py writes from a scenario (plain text, one key a line):
//
//   limits X_MIN X_MAX Z_MIN Z_MAX
//   safety_margin M
//   vehicle L_B W H
//   resolution R
//   start X Z Q7
//   goal X Z TOLERANCE
//   goal_bias P
//   step_xz D
//   k_rrt K
//   arm_metric_weight W
//   piece OBSTACLE N X0 Z0 ... X(N-1) Z(N-1)     (a convex piece, counter-clockwise)
//
// Numbers are Python's repr of the scenario's doubles (they read back to the same bits).
#pragma once

#include "scene.hpp"

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

namespace arslrm {

struct Problem {
    Scene scene;
    Vehicle vehicle{};
    double resolution = 0.0;
    double start[3] = {0, 0, 0};
    double goal[2] = {0, 0};
    double tolerance = 0.0;
    double goal_bias = 0.0;
    double step_xz = 0.0;
    double k_rrt = 0.0;
    double arm_metric_weight = 0.0;
};

inline Problem read_problem(const std::string &path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read problem file " + path);
    Problem p;
    std::set<std::string> seen;
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
        ++lineno;
        auto hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        std::istringstream ss(line);
        std::string key;
        if (!(ss >> key)) continue;
        auto num = [&]() {
            std::string tok;
            if (!(ss >> tok)) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": missing number after " + key);
            std::size_t used = 0;
            double v = std::stod(tok, &used);
            if (used != tok.size()) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": bad number " + tok);
            return v;
        };
        if (key == "limits") {
            p.scene.limits.x = {num(), num()};
            p.scene.limits.z = {num(), num()};
        } else if (key == "safety_margin") {
            p.scene.safety_margin = num();
        } else if (key == "vehicle") {
            p.vehicle.l_b = num();
            p.vehicle.w = num();
            p.vehicle.h = num();
        } else if (key == "resolution") {
            p.resolution = num();
        } else if (key == "start") {
            for (double &v : p.start) v = num();
        } else if (key == "goal") {
            p.goal[0] = num();
            p.goal[1] = num();
            p.tolerance = num();
        } else if (key == "goal_bias") {
            p.goal_bias = num();
        } else if (key == "step_xz") {
            p.step_xz = num();
        } else if (key == "k_rrt") {
            p.k_rrt = num();
        } else if (key == "arm_metric_weight") {
            p.arm_metric_weight = num();
        } else if (key == "piece") {
            double ob = num();
            double n = num();
            if (ob < 0 || n < 3) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": bad piece");
            std::vector<P2> pts;
            for (int i = 0; i < static_cast<int>(n); ++i) {
                double x = num();
                double z = num();
                pts.push_back({x, z});
            }
            p.scene.push(static_cast<std::size_t>(ob), pts);
        } else {
            throw std::runtime_error(path + ":" + std::to_string(lineno) + ": unknown key " + key);
        }
        std::string extra;
        if (ss >> extra) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": trailing " + extra);
        seen.insert(key);
    }
    for (const char *k : {"limits", "safety_margin", "vehicle", "resolution", "start", "goal", "goal_bias", "step_xz",
                          "k_rrt", "arm_metric_weight"})
        if (!seen.count(k)) throw std::runtime_error(path + ": missing " + k);
    return p;
}

}  // namespace arslrm
