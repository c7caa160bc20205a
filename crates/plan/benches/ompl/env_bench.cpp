// ferrobot's OMPL baseline driver for `ferrobot bench sample` (compiled at bench time against the
// system's OMPL, e.g. Debian's libompl-dev 1.5.2; no OMPL code is kept in this repository).
//
// Loads an OMPL grid world (tests/resources/envN.txt format) with the validity rule of OMPL's
// tests/resources/environment2D.h + tests/geometric/2d/2DmapSetup.h: bounds [0,W] x [0,H], a
// state is valid iff cell (floor x, floor y) is inside the grid and 0. Runs one planner N times
// from one SimpleSetup (cleared between runs), each solve() under the same time limit, then
// simplifySolution(), and prints one JSON object with per-run results.
//
// A `.se2` file instead of ENV.txt is an omplapp planar problem as ferrobot reads it (bounds,
// start, goal, the robot's and the world's footprint triangles): SE(2) with OMPL's
// SE2StateSpace, and a pose is valid iff it is inside the bounds and no placed robot triangle
// overlaps a world triangle (separating axes), world triangles bucketed in the same uniform grid
// (cell = the robot's reach) as ferrobot's checker.
//
// usage: env_bench ENV.txt|PROBLEM.se2 rrtconnect|rrtstar RUNS TIME_LIMIT_S RESOLUTION SEED
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/config.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

struct Grid {
  int width = 0, height = 0, start[2] = {0, 0}, goal[2] = {0, 0};
  std::vector<std::vector<int>> cells;  // cells[x][y]
};

static bool read_after(std::istream &in, const std::string &key) {
  std::string word;
  while (in >> word) {
    if (word == key) return true;
  }
  return false;
}

static bool load(const char *path, Grid &g) {
  std::ifstream in(path);
  if (!in) return false;
  if (!read_after(in, "discretization(cells):") || !(in >> g.width >> g.height)) return false;
  if (!read_after(in, "start(cells):") || !(in >> g.start[0] >> g.start[1])) return false;
  if (!read_after(in, "end(cells):") || !(in >> g.goal[0] >> g.goal[1])) return false;
  if (!read_after(in, "environment:")) return false;
  g.cells.assign(g.width, std::vector<int>(g.height, 0));
  // The same stream order as OMPL's loader: `in >> grid[i][j]` for i < W, j < H.
  for (int i = 0; i < g.width; ++i)
    for (int j = 0; j < g.height; ++j)
      if (!(in >> g.cells[i][j])) return false;
  return true;
}

using Tri = std::array<double, 6>;  // x0 y0 x1 y1 x2 y2

struct Se2Problem {
  double bounds[4] = {0, 0, 0, 0}, start[3] = {0, 0, 0}, goal[3] = {0, 0, 0};
  std::vector<Tri> robot, world;
  std::vector<std::array<double, 4>> boxes;  // world triangles' lo x, lo y, hi x, hi y
  double origin[2] = {0, 0}, cell = 1;
  int size[2] = {1, 1};
  std::vector<std::vector<int>> cells;
};

static std::array<double, 4> box_of(const Tri &t) {
  return {std::min({t[0], t[2], t[4]}), std::min({t[1], t[3], t[5]}), std::max({t[0], t[2], t[4]}),
          std::max({t[1], t[3], t[5]})};
}

static bool load_se2(const char *path, Se2Problem &p) {
  std::ifstream in(path);
  std::string word;
  int n = 0;
  if (!(in >> word >> p.bounds[0] >> p.bounds[1] >> p.bounds[2] >> p.bounds[3]) || word != "bounds") return false;
  if (!(in >> word >> p.start[0] >> p.start[1] >> p.start[2]) || word != "start") return false;
  if (!(in >> word >> p.goal[0] >> p.goal[1] >> p.goal[2]) || word != "goal") return false;
  for (auto *list : {&p.robot, &p.world}) {
    if (!(in >> word >> n)) return false;
    list->resize(n);
    for (auto &t : *list)
      for (double &v : t)
        if (!(in >> v)) return false;
  }
  double reach = 1e-3, lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const auto &t : p.robot)
    for (int k = 0; k < 3; ++k) reach = std::max(reach, std::hypot(t[2 * k], t[2 * k + 1]));
  for (const auto &t : p.world) {
    auto b = box_of(t);
    p.boxes.push_back(b);
    lo[0] = std::min(lo[0], b[0]), lo[1] = std::min(lo[1], b[1]);
    hi[0] = std::max(hi[0], b[2]), hi[1] = std::max(hi[1], b[3]);
  }
  p.cell = reach;
  p.origin[0] = lo[0], p.origin[1] = lo[1];
  for (int a = 0; a < 2; ++a) p.size[a] = std::max(1, static_cast<int>(std::ceil((hi[a] - lo[a]) / reach)));
  p.cells.assign(p.size[0] * p.size[1], {});
  for (int i = 0; i < static_cast<int>(p.boxes.size()); ++i) {
    const auto &b = p.boxes[i];
    auto c = [&](double v, int a) {
      return std::min(p.size[a] - 1, std::max(0, static_cast<int>(std::floor((v - p.origin[a]) / p.cell))));
    };
    for (int y = c(b[1], 1); y <= c(b[3], 1); ++y)
      for (int x = c(b[0], 0); x <= c(b[2], 0); ++x) p.cells[y * p.size[0] + x].push_back(i);
  }
  return true;
}

static bool overlap(const Tri &a, const Tri &b) {
  for (const Tri *t : {&a, &b})
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      const double ax = (*t)[2 * j + 1] - (*t)[2 * i + 1], ay = (*t)[2 * i] - (*t)[2 * j];
      double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
      for (int k = 0; k < 3; ++k) {
        const double da = a[2 * k] * ax + a[2 * k + 1] * ay, db = b[2 * k] * ax + b[2 * k + 1] * ay;
        a0 = std::min(a0, da), a1 = std::max(a1, da), b0 = std::min(b0, db), b1 = std::max(b1, db);
      }
      if (a1 < b0 || b1 < a0) return false;
    }
  return true;
}

static bool se2_valid(const Se2Problem &p, double x, double y, double theta) {
  if (!(x >= p.bounds[0] && x < p.bounds[1] && y >= p.bounds[2] && y < p.bounds[3])) return false;
  const double s = std::sin(theta), c = std::cos(theta);
  std::vector<Tri> placed(p.robot.size());
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (std::size_t i = 0; i < p.robot.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double u = p.robot[i][2 * k], v = p.robot[i][2 * k + 1];
      placed[i][2 * k] = c * u - s * v + x;
      placed[i][2 * k + 1] = s * u + c * v + y;
      lo[0] = std::min(lo[0], placed[i][2 * k]), hi[0] = std::max(hi[0], placed[i][2 * k]);
      lo[1] = std::min(lo[1], placed[i][2 * k + 1]), hi[1] = std::max(hi[1], placed[i][2 * k + 1]);
    }
  auto c_of = [&](double v, int a) {
    return std::min(p.size[a] - 1, std::max(0, static_cast<int>(std::floor((v - p.origin[a]) / p.cell))));
  };
  for (int gy = c_of(lo[1], 1); gy <= c_of(hi[1], 1); ++gy)
    for (int gx = c_of(lo[0], 0); gx <= c_of(hi[0], 0); ++gx)
      for (int t : p.cells[gy * p.size[0] + gx]) {
        const auto &b = p.boxes[t];
        if (b[0] <= hi[0] && lo[0] <= b[2] && b[1] <= hi[1] && lo[1] <= b[3])
          for (const auto &r : placed)
            if (overlap(r, p.world[t])) return false;
      }
  return true;
}

static bool ends_with(const std::string &s, const std::string &suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

int main(int argc, char **argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: %s ENV.txt rrtconnect|rrtstar RUNS TIME_LIMIT_S RESOLUTION SEED\n", argv[0]);
    return 2;
  }
  const bool se2 = ends_with(argv[1], ".se2");
  Grid grid;
  Se2Problem app;
  if (se2 ? !load_se2(argv[1], app) : !load(argv[1], grid)) {
    std::fprintf(stderr, "%s: not an OMPL grid world or .se2 problem\n", argv[1]);
    return 2;
  }
  const std::string planner_name = argv[2];
  const int runs = std::atoi(argv[3]);
  const double time_limit = std::atof(argv[4]);
  const double resolution = std::atof(argv[5]);
  ompl::RNG::setSeed(std::strtoul(argv[6], nullptr, 10));
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);

  ob::StateSpacePtr space;
  if (se2) {
    auto se2_space = std::make_shared<ob::SE2StateSpace>();
    ob::RealVectorBounds bounds(2);
    bounds.setLow(0, app.bounds[0]);
    bounds.setHigh(0, app.bounds[1]);
    bounds.setLow(1, app.bounds[2]);
    bounds.setHigh(1, app.bounds[3]);
    se2_space->setBounds(bounds);
    space = se2_space;
  } else {
    auto grid_space = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds bounds(2);
    bounds.setLow(0, 0.0);
    bounds.setHigh(0, grid.width);
    bounds.setLow(1, 0.0);
    bounds.setHigh(1, grid.height);
    grid_space->setBounds(bounds);
    space = grid_space;
  }
  og::SimpleSetup ss(space);
  const Grid *g = &grid;
  const Se2Problem *a = &app;
  if (se2) {
    ss.setStateValidityChecker([a](const ob::State *state) {
      const auto *s = state->as<ob::SE2StateSpace::StateType>();
      return se2_valid(*a, s->getX(), s->getY(), s->getYaw());
    });
  } else {
    ss.setStateValidityChecker([g](const ob::State *state) {
      const double *v = state->as<ob::RealVectorStateSpace::StateType>()->values;
      const int x = static_cast<int>(std::floor(v[0])), y = static_cast<int>(std::floor(v[1]));
      if (x < 0 || y < 0 || x >= g->width || y >= g->height) return false;
      return g->cells[x][y] == 0;
    });
  }
  ss.getSpaceInformation()->setStateValidityCheckingResolution(resolution);
  ob::ScopedState<> start(space), goal(space);
  if (se2) {
    for (int k = 0; k < 3; ++k) {
      start[k] = app.start[k];
      goal[k] = app.goal[k];
    }
  } else {
    start[0] = grid.start[0];
    start[1] = grid.start[1];
    goal[0] = grid.goal[0];
    goal[1] = grid.goal[1];
  }
  ss.setStartAndGoalStates(start, goal);
  if (planner_name == "rrtconnect") {
    ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
  } else if (planner_name == "rrtstar") {
    ss.setPlanner(std::make_shared<og::RRTstar>(ss.getSpaceInformation()));
  } else {
    std::fprintf(stderr, "unknown planner %s (rrtconnect, rrtstar)\n", planner_name.c_str());
    return 2;
  }
  ss.setup();

  std::ostringstream out;
  out.precision(17);
  out << "{\"planner\":\"" << planner_name << "\",\"runs\":[";
  for (int run = 0; run < runs; ++run) {
    ss.clear();
    const ob::PlannerStatus status = ss.solve(time_limit);
    const bool solved = status == ob::PlannerStatus::EXACT_SOLUTION;
    double raw_length = 0.0, length = 0.0, simplify_s = 0.0;
    bool valid = false;
    if (solved) {
      raw_length = ss.getSolutionPath().length();
      ss.simplifySolution();
      simplify_s = ss.getLastSimplificationTime();
      length = ss.getSolutionPath().length();
      valid = ss.getSolutionPath().check();
    }
    out << (run ? "," : "") << "{\"solved\":" << (solved ? "true" : "false")
        << ",\"solve_s\":" << ss.getLastPlanComputationTime() << ",\"simplify_s\":" << simplify_s
        << ",\"raw_length\":" << raw_length << ",\"length\":" << length << ",\"valid\":" << (valid ? "true" : "false")
        << "}";
  }
  // Debian's build leaves OMPL_VERSION empty; the numeric parts are always set.
  out << "],\"ompl_version\":\"" << OMPL_MAJOR_VERSION << "." << OMPL_MINOR_VERSION << "." << OMPL_PATCH_VERSION
      << "\"}";
  std::cout << out.str() << std::endl;
  return 0;
}
