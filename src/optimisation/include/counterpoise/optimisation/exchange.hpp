#pragma once
// The exchange (cutting-plane) solvers: solve on a working set of rows, scan every row of the
// pool, add the worst violators, re-solve, until nothing is violated. Two solvers share the loop:
//   - exchangeIpopt: any strategy, Ipopt on the physical parameters (exact AD Hessian, sparse
//     Jacobian); a local optimum.
//   - exchangeConvex (convex.hpp): strategies linear in suitable coordinates, by LP; global.
// A held row still violated beyond the tolerance after a solve ends in DidNotConverge.
#include <map>
#include <set>
#include <string>
#include <vector>

#include "counterpoise/optimisation/nlp.hpp"
#include "counterpoise/optimisation/rows.hpp"

namespace counterpoise {

struct WorkingSet {
  std::vector<Row> rows;
  std::set<Row> held;
  // The last solve's multipliers (rows, and the variables' bounds in the program's order), for a
  // warm start of the next.
  std::map<Row, double> lambda;
  std::vector<double> z_lo, z_hi;
  bool add(const Row& r) {
    if (!held.insert(r).second) return false;
    rows.push_back(r);
    return true;
  }
};

enum class ExchangeStatus { Converged, SolverFailed, DidNotConverge };
const char* toString(ExchangeStatus s);

struct ExchangeResult {
  ExchangeStatus status = ExchangeStatus::Converged;
  std::string solver_status;  // the last solve's status in the solver's own words (Ipopt or Clp)
  std::string message;        // what went wrong, for the user
  std::vector<double> x;      // flat parameters (ParameterLayout)
  double t_Nm = 0;            // peak motor torque over the pool at x
  int rounds = 0;
  int iterations = 0;  // solver iterations over all rounds
};

struct ExchangeOptions {
  int max_rounds = 80;
  double tol = 1e-8;        // a row counts as violated below -tol (scaled units, see RowScales)
  int threads = 1;
  bool warm = false;  // x0 is a previous solution (a re-solve after the search added rows)
  IpoptSettings ipopt;
  double inertia_weight_Nm_per_kgm2 = 0;  // secondary objective terms (design's compensation.objective)
  double rms_weight = 0;
  std::vector<int> rms_samples;            // pool samples of the RMS term
};

// Every violated row of the pool and the theta points at (x, t), worst first, at most `keep`.
std::vector<std::pair<double, Row>> scanViolations(const RowEvaluator& e, const double* x, double t, double tol, std::size_t keep,
                                                   int threads);
// The largest |motor torque| over the pool at x; `sample` receives where (ties: the lowest index).
double poolPeak(const RowEvaluator& e, const double* x, int threads, int* sample = nullptr);
// Rows that give the first solve the shape of the workspace: each leg's extremes and a spread.
void seedWorkingSet(const RowEvaluator& e, WorkingSet& ws);

ExchangeResult exchangeIpopt(const RowEvaluator& e, WorkingSet& ws, const std::vector<double>& x0, const ExchangeOptions& o);

// Parallel-for over [0, n) in contiguous chunks on up to `threads` threads; f(begin, end, chunk).
void parallelChunks(int n, int threads, const std::function<void(int, int, int)>& f);
// Runs f(i) for i in [0, n) on up to `threads` threads, each taking the next index when it is
// free (tasks of uneven cost balance themselves). f must write only what index i owns, so the
// results do not depend on the threads; the first exception is rethrown after all have stopped.
// Inside a parallelTaskGraph, threads of the graph that wait with nothing to start join the loop
// as well, for as long as they have nothing else to do.
void parallelTasks(int n, int threads, const std::function<void(int)>& f);
// How many times a parallelTasks loop has taken in a waiting graph thread, and how many graph
// threads wait now (for tests).
long helpersRecruited();
int graphThreadsWaiting();
// Runs tasks [0, n) on up to `threads` threads, task i only after every task in after[i] (each
// with a smaller index) has finished; a free thread takes the first ready task by index.
// f(i, inner) gets the threads task i may use inside: all of them when it is the only task
// running and no other is ready, else one (and the graph's waiting threads help its parallelTasks
// loops later). As with parallelTasks, f writes only what task i
// owns; the first exception is rethrown after all have stopped.
void parallelTaskGraph(const std::vector<std::vector<int>>& after, int threads, const std::function<void(int, int)>& f);
// The threads each of `tasks` parallel tasks gets inside: one when they share the threads, all of
// them when there is a single task.
inline int threadsPerTask(int threads, int tasks) { return threads > 1 && tasks > 1 ? 1 : threads; }

}  // namespace counterpoise
