// arslrm's bridge problem in native OMPL: RRTstar / InformedRRTstar with a C++ port of the
// project's footprint check (scene.hpp) as state validity checker and its certified edge
// check (edge.rs `Geometric`) as motion validator. Set up as peers.py sets up OMPL's Python
// run (see README.md here); one run per process (ompl::RNG::setSeed works only before the
// first RNG exists).
//
//   arslrm-ompl plan PROBLEM --planner RRTstar|InformedRRTstar --seed S (--time T | --iterations N)
//               [--foci K] [--motion-check edge-rs|ompl]          -> one JSON object on stdout
//   arslrm-ompl check PROBLEM STATES OUT    STATES: n x 4 float64 (x, z, pitch, q7);
//                                           OUT: n x 3 float64 (collision 0/1, clearance, limit slack)
//   arslrm-ompl edges PROBLEM EDGES OUT     EDGES: n x 6 float64 (a, b as (x, z, q7));
//                                           OUT: n x 2 float64 (valid 0/1, poses checked)
//   (check and edges print {"n": ..., "ns_per_query": ...} of a second, timed pass)

#include "problem.hpp"

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/config.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

namespace ob = ompl::base;
namespace og = ompl::geometric;
using arslrm::Footprint;
using arslrm::Problem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// peers.py's `wrap` (the goal poses and the start yaw are set as there).
double py_wrap(double a) {
    a = std::fmod(a + M_PI, 2.0 * M_PI);
    if (a <= 0.0) a += 2.0 * M_PI;
    return a - M_PI;
}

std::string num(double x) {
    if (!std::isfinite(x)) return "null";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}

struct Counters {
    std::uint64_t validity = 0, motion = 0, goal = 0;
};

// Scenario.is_collision((x, z, 0, q7)) of peers.py, natively.
class FootprintValidity : public ob::StateValidityChecker {
public:
    FootprintValidity(const ob::SpaceInformationPtr &si, const Problem &p, Counters &n)
        : ob::StateValidityChecker(si), p_(p), n_(n) {}

    bool isValid(const ob::State *s) const override {
        ++n_.validity;
        const auto *st = s->as<ob::SE2StateSpace::StateType>();
        double q[4] = {st->getX(), st->getY(), 0.0, st->getYaw()};
        return !p_.scene.is_collision(Footprint(p_.vehicle, q));
    }

    // The pose's budget: clearance above the margin, or limit slack, whichever is less.
    double clearance(const ob::State *s) const override {
        const auto *st = s->as<ob::SE2StateSpace::StateType>();
        double q[4] = {st->getX(), st->getY(), 0.0, st->getYaw()};
        auto chk = p_.scene.check(Footprint(p_.vehicle, q));
        return std::fmin(chk.clearance.distance - p_.scene.safety_margin, chk.limit_slack);
    }

private:
    const Problem &p_;
    Counters &n_;
};

// Scenario.motion_valid(a, b) of peers.py (edge.rs Geometric::check_edge), natively.
class CertifiedMotion : public ob::MotionValidator {
public:
    CertifiedMotion(const ob::SpaceInformationPtr &si, const arslrm::Geometric &g, Counters &n)
        : ob::MotionValidator(si), g_(g), n_(n) {}

    bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
        ++n_.motion;
        const auto *a = s1->as<ob::SE2StateSpace::StateType>();
        const auto *b = s2->as<ob::SE2StateSpace::StateType>();
        double qa[3] = {a->getX(), a->getY(), a->getYaw()};
        double qb[3] = {b->getX(), b->getY(), b->getYaw()};
        bool ok = g_.edge_valid(qa, qb);
        if (ok) ++valid_;
        else ++invalid_;
        return ok;
    }

    // Not used by RRT*; no last valid state is computed (the start, at fraction 0).
    bool checkMotion(const ob::State *s1, const ob::State *s2, std::pair<ob::State *, double> &last) const override {
        bool ok = checkMotion(s1, s2);
        if (!ok) {
            if (last.first) si_->copyState(last.first, s1);
            last.second = 0.0;
        }
        return ok;
    }

    std::uint64_t checkedValid() const { return valid_; }

private:
    const arslrm::Geometric &g_;
    Counters &n_;
    mutable std::uint64_t valid_ = 0, invalid_ = 0;
};

// peers.py's EndEffectorGoal: end effector within `tolerance` of `point`; goal poses drawn as
// MP-ARM's goal bias does, or (InformedRRTstar) `foci` fixed poses cycled.
class EndEffectorGoal : public ob::GoalSampleableRegion {
public:
    EndEffectorGoal(const ob::SpaceInformationPtr &si, const Problem &p, ompl::RNG &rng, unsigned foci, Counters &n)
        : ob::GoalSampleableRegion(si), p_(p), rng_(rng), foci_(foci), n_(n) {
        setThreshold(p.tolerance);
    }

    double distanceGoal(const ob::State *s) const override {
        ++n_.goal;
        const auto *st = s->as<ob::SE2StateSpace::StateType>();
        double q[4] = {st->getX(), st->getY(), 0.0, st->getYaw()};
        arslrm::P2 e = arslrm::end_effector(p_.vehicle, q);
        return std::hypot(e[0] - p_.goal[0], e[1] - p_.goal[1]);
    }

    void sampleGoal(ob::State *s) const override {
        double th, rad, phi;
        if (foci_) {
            th = -M_PI + 2.0 * M_PI * (static_cast<double>(k_ % foci_) + 0.5) / foci_;
            ++k_;
            rad = phi = 0.0;
        } else {
            th = rng_.uniformReal(-M_PI, M_PI);
            rad = 0.5 * p_.tolerance * std::sqrt(rng_.uniform01());
            phi = rng_.uniformReal(-M_PI, M_PI);
        }
        auto *st = s->as<ob::SE2StateSpace::StateType>();
        double lb = p_.vehicle.l_b;
        st->setX(p_.goal[0] + rad * std::cos(phi) - lb * std::cos(th));
        st->setY(p_.goal[1] + rad * std::sin(phi) + lb * std::sin(th));
        st->setYaw(py_wrap(th));
    }

    unsigned int maxSampleCount() const override { return foci_ ? foci_ : 1u << 30; }

private:
    const Problem &p_;
    ompl::RNG &rng_;
    unsigned foci_;
    mutable unsigned long k_ = 0;
    Counters &n_;
};

[[noreturn]] void usage(const char *why) {
    std::cerr << "arslrm-ompl: " << why << "\n"
              << "usage: arslrm-ompl plan PROBLEM --planner RRTstar|InformedRRTstar --seed S (--time T | --iterations N)\n"
              << "                   [--foci K] [--motion-check edge-rs|ompl]\n"
              << "       arslrm-ompl check PROBLEM STATES OUT\n"
              << "       arslrm-ompl edges PROBLEM EDGES OUT\n";
    std::exit(2);
}

int plan(int argc, char **argv) {
    if (argc < 3) usage("plan needs a problem file");
    std::string problem_path = argv[2];
    std::string planner_name, motion_check = "edge-rs";
    long seed = -1;
    double time_budget = -1.0;
    long iter_budget = -1;
    unsigned foci = 36;
    for (int i = 3; i < argc; ++i) {
        std::string a = argv[i];
        auto val = [&]() -> std::string {
            if (i + 1 >= argc) usage(("missing value after " + a).c_str());
            return argv[++i];
        };
        if (a == "--planner") planner_name = val();
        else if (a == "--seed") seed = std::stol(val());
        else if (a == "--time") time_budget = std::stod(val());
        else if (a == "--iterations") iter_budget = std::stol(val());
        else if (a == "--foci") foci = static_cast<unsigned>(std::stoul(val()));
        else if (a == "--motion-check") motion_check = val();
        else usage(("unknown option " + a).c_str());
    }
    if (planner_name != "RRTstar" && planner_name != "InformedRRTstar") usage("--planner RRTstar or InformedRRTstar");
    if (seed < 0) usage("--seed S needed");
    if ((time_budget < 0) == (iter_budget < 0)) usage("one of --time T and --iterations N");
    if (motion_check != "edge-rs" && motion_check != "ompl") usage("--motion-check edge-rs or ompl");

    // Before anything else: OMPL takes a seed only before its first RNG exists.
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed));
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);

    const Problem p = arslrm::read_problem(problem_path);
    const auto &lim = p.scene.limits;
    Counters n;

    auto space = std::make_shared<ob::SE2StateSpace>();
    ob::RealVectorBounds bounds(2);
    bounds.setLow(0, lim.x[0]);
    bounds.setHigh(0, lim.x[1]);
    bounds.setLow(1, lim.z[0]);
    bounds.setHigh(1, lim.z[1]);
    space->setBounds(bounds);
    // SE2 distance = |dxz| + w |dq7|, w = planner.arm_metric_weight (as peers.py).
    space->setSubspaceWeight(1, p.arm_metric_weight);
    // --motion-check ompl: OMPL's discrete validator, a pure translation checked every resolution.
    double r2_extent = std::hypot(lim.x[1] - lim.x[0], lim.z[1] - lim.z[0]);
    space->setLongestValidSegmentFraction(p.resolution / r2_extent);
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker(std::make_shared<FootprintValidity>(si, p, n));
    arslrm::Geometric geometric{&p.vehicle, &p.scene, p.resolution};
    std::shared_ptr<CertifiedMotion> mv;
    if (motion_check == "edge-rs") {
        mv = std::make_shared<CertifiedMotion>(si, geometric, n);
        si->setMotionValidator(mv);
    }
    si->setup();
    ompl::RNG rng;  // the goal's, created where peers.py creates it (after si.setup())
    bool informed = planner_name == "InformedRRTstar";
    auto goal = std::make_shared<EndEffectorGoal>(si, p, rng, informed ? foci : 0u, n);

    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<ob::SE2StateSpace> start(space);
    start->setX(p.start[0]);
    start->setY(p.start[1]);
    start->setYaw(py_wrap(p.start[2]));
    pdef->addStartState(start);
    pdef->setGoal(goal);
    pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));

    std::shared_ptr<og::RRTstar> planner;
    if (informed) planner = std::make_shared<og::InformedRRTstar>(si);
    else planner = std::make_shared<og::RRTstar>(si);
    planner->setProblemDefinition(pdef);
    planner->setRange(p.step_xz);
    planner->setGoalBias(p.goal_bias);
    // k = k_rrt ln n as MP-ARM (OMPL: k = rewireFactor * e (1 + 1/d) ln n, d = 3).
    planner->setKNearest(true);
    planner->setRewireFactor(p.k_rrt / (M_E * (1.0 + 1.0 / 3.0)));
    planner->setup();

    bool have_first = false;
    double first_s = 0.0;
    unsigned first_it = 0;
    Clock::time_point t0;
    og::RRTstar *pl = planner.get();
    // Called once per iteration (RRTstar's `while (ptc == false)`), as peers.py's Python ptc.
    ob::PlannerTerminationCondition ptc([&]() {
        Clock::time_point t = Clock::now();
        unsigned it = pl->numIterations();
        if (!have_first && std::isfinite(pl->bestCost().value())) {
            have_first = true;
            first_s = seconds(t - t0);
            first_it = it;
        }
        return time_budget >= 0 ? seconds(t - t0) >= time_budget : static_cast<long>(it) >= iter_budget;
    });
    t0 = Clock::now();
    ob::PlannerStatus status = planner->solve(ptc);
    double solve_s = seconds(Clock::now() - t0);
    bool solved = pdef->hasExactSolution();

    std::string out = "{";
    out += "\"planner\": \"" + planner_name + " (C++)\"";
    out += ", \"seed\": " + std::to_string(seed);
    if (time_budget >= 0) out += ", \"budget\": [\"time\", " + num(time_budget) + "]";
    else out += ", \"budget\": [\"iterations\", " + std::to_string(iter_budget) + "]";
    out += std::string(", \"solved\": ") + (solved ? "true" : "false");
    out += ", \"status\": \"" + status.asString() + "\"";
    out += ", \"iterations\": " + std::to_string(planner->numIterations());
    out += ", \"time_s\": " + num(solve_s);
    out += ", \"first_solution_s\": " + (have_first ? num(first_s) : std::string("null"));
    out += ", \"first_solution_iteration\": " + (have_first ? std::to_string(first_it) : std::string("null"));
    out += ", \"motion_check\": \"" + motion_check + "\"";
    out += ", \"ompl_version\": \"" + std::to_string(OMPL_MAJOR_VERSION) + "." + std::to_string(OMPL_MINOR_VERSION) + "." +
           std::to_string(OMPL_PATCH_VERSION) + "\"";
    out += ", \"counts\": {\"state_validity\": " + std::to_string(n.validity) + ", \"motion\": " + std::to_string(n.motion) +
           ", \"motion_valid\": " + std::to_string(mv ? mv->checkedValid() : 0) +
           ", \"certifier_poses\": " + std::to_string(geometric.poses_checked) + ", \"goal_distance\": " + std::to_string(n.goal) +
           "}";
    if (solved) {
        auto path = pdef->getSolutionPath()->as<og::PathGeometric>();
        out += ", \"ompl_cost\": " + num(planner->bestCost().value());
        out += ", \"waypoints\": [";
        for (std::size_t i = 0; i < path->getStateCount(); ++i) {
            const auto *st = path->getState(i)->as<ob::SE2StateSpace::StateType>();
            if (i) out += ", ";
            out += "[" + num(st->getX()) + ", " + num(st->getY()) + ", " + num(st->getYaw()) + "]";
        }
        out += "]";
    }
    out += "}";
    std::cout << out << std::endl;
    return 0;
}

std::vector<double> read_doubles(const std::string &path, std::size_t width) {
    std::FILE *f = std::fopen(path.c_str(), "rb");
    if (!f) throw std::runtime_error("cannot read " + path);
    std::vector<double> v;
    double buf[4096];
    std::size_t got;
    while ((got = std::fread(buf, sizeof(double), 4096, f)) > 0) v.insert(v.end(), buf, buf + got);
    std::fclose(f);
    if (v.size() % width) throw std::runtime_error(path + ": not a multiple of " + std::to_string(width) + " doubles");
    return v;
}

void write_doubles(const std::string &path, const std::vector<double> &v) {
    std::FILE *f = std::fopen(path.c_str(), "wb");
    if (!f || std::fwrite(v.data(), sizeof(double), v.size(), f) != v.size()) throw std::runtime_error("cannot write " + path);
    std::fclose(f);
}

int check(int argc, char **argv) {
    if (argc != 5) usage("check PROBLEM STATES OUT");
    const Problem p = arslrm::read_problem(argv[2]);
    std::vector<double> qs = read_doubles(argv[3], 4);
    std::size_t n = qs.size() / 4;
    std::vector<double> out(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
        Footprint fp(p.vehicle, &qs[4 * i]);
        auto chk = p.scene.check(fp);
        out[3 * i] = p.scene.is_collision(fp) ? 1.0 : 0.0;
        out[3 * i + 1] = chk.clearance.distance;
        out[3 * i + 2] = chk.limit_slack;
    }
    write_doubles(argv[4], out);
    // A timed pass of the boolean query alone (footprint from q included).
    std::size_t hits = 0;
    auto t = Clock::now();
    for (std::size_t i = 0; i < n; ++i) hits += p.scene.is_collision(Footprint(p.vehicle, &qs[4 * i]));
    double s = seconds(Clock::now() - t);
    // As `cargo bench --bench footprint` (is_collision_fast) measures: the first 1024 footprints
    // built beforehand, the same batch again and again.
    std::vector<Footprint> fps;
    for (std::size_t i = 0; i < std::min<std::size_t>(n, 1024); ++i) fps.emplace_back(p.vehicle, &qs[4 * i]);
    std::size_t reps = fps.empty() ? 0 : 2'000'000 / fps.size(), hits2 = 0;
    auto t2 = Clock::now();
    for (std::size_t r = 0; r < reps; ++r)
        for (const Footprint &fp : fps) hits2 += p.scene.is_collision(fp);
    double s2 = seconds(Clock::now() - t2);
    std::cout << "{\"n\": " << n << ", \"collisions\": " << hits << ", \"ns_per_query\": " << num(1e9 * s / std::max<std::size_t>(n, 1))
              << ", \"ns_per_query_batch1024\": " << num(fps.empty() ? 0.0 : 1e9 * s2 / (reps * fps.size()))
              << ", \"batch_hits\": " << hits2 << "}" << std::endl;
    return 0;
}

int edges(int argc, char **argv) {
    if (argc != 5) usage("edges PROBLEM EDGES OUT");
    const Problem p = arslrm::read_problem(argv[2]);
    std::vector<double> es = read_doubles(argv[3], 6);
    std::size_t n = es.size() / 6;
    arslrm::Geometric g{&p.vehicle, &p.scene, p.resolution};
    std::vector<double> out(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
        std::uint64_t before = g.poses_checked;
        out[2 * i] = g.edge_valid(&es[6 * i], &es[6 * i + 3]) ? 1.0 : 0.0;
        out[2 * i + 1] = static_cast<double>(g.poses_checked - before);
    }
    write_doubles(argv[4], out);
    std::size_t ok = 0;
    auto t = Clock::now();
    for (std::size_t i = 0; i < n; ++i) ok += g.edge_valid(&es[6 * i], &es[6 * i + 3]);
    double s = seconds(Clock::now() - t);
    std::cout << "{\"n\": " << n << ", \"valid\": " << ok << ", \"ns_per_query\": " << num(1e9 * s / std::max<std::size_t>(n, 1))
              << "}" << std::endl;
    return 0;
}

}  // namespace

int main(int argc, char **argv) {
    if (argc < 2) usage("no command");
    std::string cmd = argv[1];
    try {
        if (cmd == "plan") return plan(argc, argv);
        if (cmd == "check") return check(argc, argv);
        if (cmd == "edges") return edges(argc, argv);
    } catch (const std::exception &e) {
        std::cerr << "arslrm-ompl: " << e.what() << "\n";
        return 1;
    }
    usage(("unknown command " + cmd).c_str());
}
