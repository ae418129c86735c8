#include "counterpoise/optimisation/exchange.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <condition_variable>
#include <cmath>
#include <cstring>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "counterpoise/design/interrupt.hpp"

namespace counterpoise {

const char* toString(ExchangeStatus s) {
  switch (s) {
    case ExchangeStatus::Converged: return "converged";
    case ExchangeStatus::SolverFailed: return "solver_failed";
    case ExchangeStatus::DidNotConverge: return "Exchange_Did_Not_Converge";
  }
  return "unknown";
}

namespace {

// Runs work(t) for t in [0, threads), t = 0 on the calling thread. An exception in a worker (an
// interrupt, an input error) is rethrown here after every worker has stopped, never left to
// terminate the process; `failed` is set as soon as one is caught.
void onThreads(int threads, const std::function<void(int)>& work, std::atomic<bool>& failed) {
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
  auto run = [&](int t) {
    try {
      work(t);
    } catch (...) {
      errors[static_cast<std::size_t>(t)] = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
  run(0);
  for (auto& th : pool) th.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace

void parallelChunks(int n, int threads, const std::function<void(int, int, int)>& f) {
  threads = std::max(1, std::min(threads, n));
  if (threads <= 1) {
    if (n > 0) f(0, n, 0);
    return;
  }
  std::atomic<bool> failed{false};
  onThreads(threads, [&](int t) {
    f(static_cast<int>(static_cast<long long>(n) * t / threads), static_cast<int>(static_cast<long long>(n) * (t + 1) / threads), t);
  }, failed);
}

namespace {

// Threads of a parallelTaskGraph that wait with nothing to start, lent to the parallelTasks loops
// that run meanwhile (a task that started with one thread inside gets help when others finish).
// A loop recruits a helper only while fewer are lent than wait; a helper leaves after its task
// when the graph wants its thread back, so the threads at work exceed the graph's by at most one
// task's length.
struct IdleThreads {
  std::mutex m;
  int waiting = 0;  // graph workers waiting
  int lent = 0;     // helpers at work in loops
  bool take() {
    const std::lock_guard<std::mutex> lock(m);
    if (lent >= waiting) return false;
    ++lent;
    return true;
  }
  bool overLent() {
    const std::lock_guard<std::mutex> lock(m);
    return lent > waiting;
  }
  void giveBack() {
    const std::lock_guard<std::mutex> lock(m);
    --lent;
  }
};
IdleThreads& idleThreads() {
  static IdleThreads t;
  return t;
}
std::atomic<long> g_helpers_recruited{0};

}  // namespace

long helpersRecruited() { return g_helpers_recruited.load(); }
int graphThreadsWaiting() {
  const std::lock_guard<std::mutex> lock(idleThreads().m);
  return idleThreads().waiting;
}

void parallelTasks(int n, int threads, const std::function<void(int)>& f) {
  threads = std::max(1, std::min(threads, n));
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex hm;
  std::vector<std::thread> helpers;
  std::vector<std::exception_ptr> helper_errors;
  // Takes the next index and runs it until none is left; a helper also leaves when the graph
  // wants its thread back.
  std::function<void(bool)> run_indices;
  // A free graph thread joins when there is an index left for it.
  const std::function<void()> recruit = [&] {
    if (next.load() >= n || failed || !idleThreads().take()) return;
    const std::lock_guard<std::mutex> lock(hm);
    try {
      helpers.emplace_back([&] {
        try {
          run_indices(true);
        } catch (...) {
          const std::lock_guard<std::mutex> el(hm);
          helper_errors.push_back(std::current_exception());
          failed = true;
        }
        idleThreads().giveBack();
      });
    } catch (...) {
      idleThreads().giveBack();  // no thread to be had: the loop goes on without the help
      return;
    }
    ++g_helpers_recruited;
  };
  run_indices = [&](bool helper) {
    for (int i = next++; i < n && !failed; i = next++) {
      recruit();
      f(i);
      if (helper && idleThreads().overLent()) break;
    }
  };
  std::exception_ptr own_error;
  try {
    if (threads <= 1)
      run_indices(false);
    else
      onThreads(threads, [&](int) { run_indices(false); }, failed);
  } catch (...) {
    own_error = std::current_exception();
    failed = true;
  }
  // Helpers may recruit others until the indices run out: join until none is left.
  for (;;) {
    std::vector<std::thread> batch;
    {
      const std::lock_guard<std::mutex> lock(hm);
      batch.swap(helpers);
    }
    if (batch.empty()) break;
    for (auto& t : batch) t.join();
  }
  if (own_error) std::rethrow_exception(own_error);
  if (!helper_errors.empty()) std::rethrow_exception(helper_errors.front());
}

void parallelTaskGraph(const std::vector<std::vector<int>>& after, int threads, const std::function<void(int, int)>& f) {
  const int n = static_cast<int>(after.size());
  for (int i = 0; i < n; ++i)
    for (int d : after[static_cast<std::size_t>(i)])
      if (d < 0 || d >= i) throw std::logic_error("parallelTaskGraph: a task may wait only for tasks before it");
  const int all = std::max(1, threads);
  threads = std::max(1, std::min(threads, n));
  if (threads <= 1) {
    for (int i = 0; i < n; ++i) f(i, all);
    return;
  }
  std::vector<int> waiting(static_cast<std::size_t>(n));
  std::vector<std::vector<int>> dependents(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    waiting[static_cast<std::size_t>(i)] = static_cast<int>(after[static_cast<std::size_t>(i)].size());
    for (int d : after[static_cast<std::size_t>(i)]) dependents[static_cast<std::size_t>(d)].push_back(i);
  }
  std::vector<char> started(static_cast<std::size_t>(n), 0);
  int unstarted = n, running = 0;
  std::mutex m;
  std::condition_variable cv;
  std::atomic<bool> failed{false};
  const auto ready = [&](int from) {
    for (int i = from; i < n; ++i)
      if (!started[static_cast<std::size_t>(i)] && waiting[static_cast<std::size_t>(i)] == 0) return i;
    return -1;
  };
  onThreads(threads, [&](int) {
    std::unique_lock<std::mutex> lock(m);
    for (;;) {
      // With nothing left to start, a worker stays until the last task ends: its thread is lent
      // to the loops of the tasks still running (IdleThreads).
      if (failed || (unstarted == 0 && running == 0)) return;
      const int i = ready(0);
      if (i < 0) {
        {
          const std::lock_guard<std::mutex> il(idleThreads().m);
          ++idleThreads().waiting;
        }
        cv.wait(lock);
        {
          const std::lock_guard<std::mutex> il(idleThreads().m);
          --idleThreads().waiting;
        }
        continue;
      }
      started[static_cast<std::size_t>(i)] = 1;
      --unstarted;
      const int inner = running == 0 && ready(i + 1) < 0 ? all : 1;
      ++running;
      lock.unlock();
      try {
        f(i, inner);
      } catch (...) {
        lock.lock();
        failed = true;
        cv.notify_all();
        throw;
      }
      lock.lock();
      --running;
      for (int d : dependents[static_cast<std::size_t>(i)]) --waiting[static_cast<std::size_t>(d)];
      cv.notify_all();
    }
  }, failed);
}

namespace {

bool worse(const std::pair<double, Row>& a, const std::pair<double, Row>& b) {
  return a.first > b.first || (a.first == b.first && a.second < b.second);
}

// Chunks no smaller than this make threads worth starting.
int threadsFor(int n, int threads) { return std::max(1, std::min(threads, n / 2048 + 1)); }

}  // namespace

std::vector<std::pair<double, Row>> scanViolations(const RowEvaluator& e, const double* x, double t, double tol, std::size_t keep,
                                                   int threads) {
  const int n = static_cast<int>(e.pool().size());
  const int th = threadsFor(n, threads);
  std::vector<std::vector<std::pair<double, Row>>> parts(static_cast<std::size_t>(th));
  parallelChunks(n, th, [&](int b, int en, int k) {
    e.violationsInRange(b, en, x, t, tol, parts[static_cast<std::size_t>(k)]);
  });
  std::vector<std::pair<double, Row>> all;
  for (auto& p : parts) all.insert(all.end(), p.begin(), p.end());
  e.violationsAtThetaPoints(x, tol, all);
  // Partial selection of the worst (deterministic: ties by row order).
  if (all.size() > keep) {
    std::nth_element(all.begin(), all.begin() + static_cast<long>(keep), all.end(), worse);
    all.resize(keep);
  }
  std::sort(all.begin(), all.end(), worse);
  return all;
}

double poolPeak(const RowEvaluator& e, const double* x, int threads, int* sample) {
  const int n = static_cast<int>(e.pool().size());
  if (n == 0) {
    if (sample) *sample = -1;
    return 0.0;
  }
  const int th = threadsFor(n, threads);
  std::vector<std::pair<double, int>> best(static_cast<std::size_t>(th), {-1.0, -1});
  parallelChunks(n, th, [&](int b, int en, int k) {
    // In blocks, so that the parameters' own quantities are formed once per block.
    constexpr int kBlock = 256;
    std::array<Vec6, kBlock> up, lo;
    for (int j0 = b; j0 < en; j0 += kBlock) {
      const int j1 = std::min(en, j0 + kBlock);
      e.motorTorquesInRange(j0, j1, x, up.data(), lo.data());
      for (int j = j0; j < j1; ++j) {
        const double p = std::max(up[static_cast<std::size_t>(j - j0)].cwiseAbs().maxCoeff(), lo[static_cast<std::size_t>(j - j0)].cwiseAbs().maxCoeff());
        if (p > best[static_cast<std::size_t>(k)].first) best[static_cast<std::size_t>(k)] = {p, j};
      }
    }
  });
  std::pair<double, int> r{-1.0, -1};
  for (const auto& b : best)
    if (b.first > r.first) r = b;
  if (sample) *sample = r.second;
  return r.first;
}

void seedWorkingSet(const RowEvaluator& e, WorkingSet& ws) {
  const int n = static_cast<int>(e.pool().size());
  // The `count` largest keys, ties by the lower index, in one pass (count is small).
  auto topBy = [&](auto key, int count, RowKind kind, int leg) {
    std::array<std::pair<double, int>, 8> top;
    int c = 0;
    const int want = std::min({count, n, static_cast<int>(top.size())});
    if (want <= 0) return;
    for (int j = 0; j < n; ++j) {
      const double v = key(j);
      if (c == want && !(v > top[static_cast<std::size_t>(c - 1)].first)) continue;  // j is later than every kept tie
      int q = c < want ? c++ : c - 1;
      for (; q > 0 && v > top[static_cast<std::size_t>(q - 1)].first; --q) top[static_cast<std::size_t>(q)] = top[static_cast<std::size_t>(q - 1)];
      top[static_cast<std::size_t>(q)] = {v, j};
    }
    for (int k = 0; k < c; ++k)
      for (int sc : e.scenarioIds()) ws.add(Row{kind, top[static_cast<std::size_t>(k)].second, leg, sc});
  };
  for (int i = 0; i < kLegs; ++i) {
    topBy([&](int j) { return e.pool()[static_cast<std::size_t>(j)].gravity_max_Nm(i); }, 3, RowKind::TorqueUpper, i);
    topBy([&](int j) { return -e.pool()[static_cast<std::size_t>(j)].gravity_min_Nm(i); }, 3, RowKind::TorqueLower, i);
  }
  // A spread of samples with all their rows, so the first solve sees the shape of the workspace
  // rather than a few extremes it could fit exactly.
  const int spread = std::min(12, n);
  std::vector<Row> rows;
  for (int k = 0; k < spread; ++k) {
    rows.clear();
    e.rowsAtSample(static_cast<int>(static_cast<long long>(k) * n / spread), rows);
    for (const Row& r : rows) ws.add(r);
  }
  for (int i = 0; i < kLegs; ++i) {
    const int np = static_cast<int>(e.theta().theta_rad[static_cast<std::size_t>(i)].size());
    for (int k : {0, np - 1})
      if (k >= 0) {
        rows.clear();
        e.rowsAtTheta(i, k, rows);
        for (const Row& r : rows) ws.add(r);
      }
  }
}

namespace {

// The working set as a nonlinear program over y = (free parameters scaled to [0, 1] by their
// bounds, t / t_scale). Objective t (+ the secondary terms), all in units of the torque scale.
class WorkingSetProgram : public NonlinearProgram {
 public:
  WorkingSetProgram(const RowEvaluator& e, WorkingSet& ws, const std::vector<double>& x_start, const ExchangeOptions& o)
      : e_(e), ws_(ws), rows_(ws.rows), o_(o), x_(x_start) {
    const ParameterLayout& L = e.layout();
    pos_.assign(static_cast<std::size_t>(L.size()), -1);
    for (int k = 0; k < L.size(); ++k)
      if (L.free(k)) {
        pos_[static_cast<std::size_t>(k)] = static_cast<int>(free_.size());
        free_.push_back(k);
        lo_.push_back(L.bound(k).lo);
        span_.push_back(L.bound(k).hi - L.bound(k).lo);
      }
    nt_ = static_cast<int>(free_.size());
    // Jacobian structure from one evaluation (it depends only on the rows' blocks).
    RowDerivatives d;
    for (int r = 0; r < static_cast<int>(rows_.size()); ++r) {
      e_.derivatives(rows_[static_cast<std::size_t>(r)], x_.data(), 0.0, false, d);
      for (const auto& [k, v] : d.grad)
        if (pos_[static_cast<std::size_t>(k)] >= 0) jac_.push_back({r, pos_[static_cast<std::size_t>(k)]});
      if (d.dt != 0) jac_.push_back({r, nt_});
      row_nnz_.push_back(static_cast<int>(jac_.size()));
    }
    // Hessian: the lower triangle within each block (rows are sums over blocks), and across a
    // leg's blocks when the RMS term couples them.
    std::vector<std::vector<int>> groups;
    for (const ElementBlock& b : L.blocks()) {
      std::vector<int> g;
      for (int k = 0; k < b.size; ++k) g.push_back(b.offset + k);
      groups.push_back(g);
    }
    if (o_.rms_weight > 0)
      for (int i = 0; i < kLegs; ++i) {
        std::vector<int> g;
        for (int b : L.blocksOfLeg(i))
          for (int k = 0; k < L.blocks()[static_cast<std::size_t>(b)].size; ++k) g.push_back(L.blocks()[static_cast<std::size_t>(b)].offset + k);
        groups.push_back(g);
      }
    hidx_.assign(static_cast<std::size_t>(nt_ * nt_), -1);
    for (int j = 0; j < nt_; ++j) {
      hidx_[static_cast<std::size_t>(j * nt_ + j)] = static_cast<int>(hess_.size());
      hess_.push_back({j, j});
    }
    for (const auto& g : groups)
      for (int a : g)
        for (int b : g) {
          const int pa = pos_[static_cast<std::size_t>(a)], pb = pos_[static_cast<std::size_t>(b)];
          if (pa < 0 || pb < 0 || pa < pb) continue;
          int& slot = hidx_[static_cast<std::size_t>(pa * nt_ + pb)];
          if (slot < 0) {
            slot = static_cast<int>(hess_.size());
            hess_.push_back({pa, pb});
          }
        }
  }

  int variables() const override { return nt_ + 1; }
  int rows() const override { return static_cast<int>(rows_.size()); }
  void variableBounds(double* lo, double* hi) const override {
    for (int j = 0; j < nt_; ++j) {
      lo[j] = 0;
      hi[j] = 1;
    }
    lo[nt_] = 0;
    hi[nt_] = 1e19;
  }
  const std::vector<std::pair<int, int>>& jacobianStructure() const override { return jac_; }
  const std::vector<std::pair<int, int>>& hessianStructure() const override { return hess_; }

  // y -> physical parameters (fixed ones at their value); no clamping: Ipopt relaxes bounds by ~1e-8.
  void toParameters(const double* y, std::vector<double>& x) const {
    x = x_;
    for (int j = 0; j < nt_; ++j) x[static_cast<std::size_t>(free_[static_cast<std::size_t>(j)])] = lo_[static_cast<std::size_t>(j)] + span_[static_cast<std::size_t>(j)] * y[j];
  }
  void setStart(const std::vector<double>& y) { y0_.assign(y.begin(), y.begin() + nt_); }
  void fromParameters(const std::vector<double>& x, double t, std::vector<double>& y) const {
    y.assign(static_cast<std::size_t>(nt_ + 1), 0.0);
    for (int j = 0; j < nt_; ++j) {
      const std::size_t k = static_cast<std::size_t>(free_[static_cast<std::size_t>(j)]);
      y[static_cast<std::size_t>(j)] = (x[k] - lo_[static_cast<std::size_t>(j)]) / span_[static_cast<std::size_t>(j)];
    }
    y[static_cast<std::size_t>(nt_)] = t / e_.scales().torque_Nm;
  }

  bool objective(const double* y, double& f, double* grad) override {
    const double ts = e_.scales().torque_Nm;
    f = y[nt_];
    if (grad) {
      for (int j = 0; j <= nt_; ++j) grad[j] = 0;
      grad[nt_] = 1;
    }
    // A proximal term (kProximal / 2) |y - y_start|^2 on the parameters: spring geometries have
    // flat directions (the same torques from other parameters) where the interior point would
    // wander; this pins them at the cost of at most n kProximal / 2 in the scaled peak.
    for (int j = 0; j < nt_; ++j) {
      const double dy = y[j] - y0_[static_cast<std::size_t>(j)];
      f += 0.5 * kProximal * dy * dy;
      if (grad) grad[j] += kProximal * dy;
    }
    if (o_.inertia_weight_Nm_per_kgm2 <= 0 && o_.rms_weight <= 0) return true;
    std::vector<double> x;
    toParameters(y, x);
    std::vector<double> gx(x.size(), 0.0);
    f += secondary(x, grad ? &gx : nullptr, nullptr, 0.0) / ts;
    if (grad)
      for (int j = 0; j < nt_; ++j) grad[j] += gx[static_cast<std::size_t>(free_[static_cast<std::size_t>(j)])] * span_[static_cast<std::size_t>(j)] / ts;
    return std::isfinite(f);
  }
  bool constraints(const double* y, double* g) override {
    refresh(y);
    std::memcpy(g, g_.data(), sizeof(double) * g_.size());
    return true;
  }
  bool jacobian(const double* y, double* values) override {
    refresh(y);
    std::memcpy(values, jv_.data(), sizeof(double) * jv_.size());
    return true;
  }
  bool hessian(const double* y, double sigma, const double* lambda, double* values) override {
    std::fill(values, values + hess_.size(), 0.0);
    for (int j = 0; j < nt_; ++j) {
      const int slot = hidx_[static_cast<std::size_t>(j * nt_ + j)];
      if (slot >= 0) values[slot] += sigma * kProximal;
    }
    std::vector<double> x;
    toParameters(y, x);
    double lmax = 0;
    for (std::size_t r = 0; r < rows_.size(); ++r) lmax = std::max(lmax, std::abs(lambda[r]));
    // Rows far from active carry multipliers near zero in the interior point: skip the smallest.
    const double cutoff = 1e-8 * lmax;
    RowDerivatives d;
    // A row's central part (a torque row's map(leg, .) . W(p), a central row's length or push) is
    // summed per sample: one nested evaluation per sample for all its rows (centralHessians).
    std::map<RowEvaluator::CentralKey, RowEvaluator::CentralWeights> central_weights;
    const bool central = e_.layout().centralBlock() != nullptr;
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      if (!(std::abs(lambda[r]) > cutoff)) continue;
      const Row& row = rows_[r];
      e_.derivatives(row, x.data(), 0.0, true, d, false);
      addHessian(d.hess, lambda[r], values);
      if (central && !isThetaRow(row.kind)) e_.addCentralHessianWeights(row, lambda[r], central_weights[{row.scenario, row.index}]);
    }
    std::vector<std::pair<std::pair<int, int>, double>> hc;
    e_.centralHessians(central_weights, x.data(), hc);
    addHessian(hc, 1.0, values);
    if (sigma != 0 && (o_.inertia_weight_Nm_per_kgm2 > 0 || o_.rms_weight > 0)) {
      std::vector<std::pair<std::pair<int, int>, double>> h;
      secondary(x, nullptr, &h, 0.0);
      addHessian(h, sigma / e_.scales().torque_Nm, values);
    }
    return true;
  }

 private:
  void addHessian(const std::vector<std::pair<std::pair<int, int>, double>>& h, double w, double* values) const {
    for (const auto& [ij, v] : h) {
      const int pa = pos_[static_cast<std::size_t>(ij.first)], pb = pos_[static_cast<std::size_t>(ij.second)];
      if (pa < 0 || pb < 0) continue;
      const int a = std::max(pa, pb), b = std::min(pa, pb);
      const int slot = hidx_[static_cast<std::size_t>(a * nt_ + b)];
      if (slot >= 0) values[slot] += w * v * span_[static_cast<std::size_t>(pa)] * span_[static_cast<std::size_t>(pb)];
    }
  }

  // The secondary terms in N m: inertia_weight * sum_i m_i r_i^2 and rms_weight * RMS of the mean
  // motor torque over the RMS samples; gradient over x and Hessian (i >= j) on request.
  double secondary(const std::vector<double>& x, std::vector<double>* grad, std::vector<std::pair<std::pair<int, int>, double>>* hess,
                   double) const {
    const ParameterLayout& L = e_.layout();
    double f = 0;
    const double wi = o_.inertia_weight_Nm_per_kgm2;
    if (wi > 0)
      for (int i = 0; i < kLegs; ++i)
        for (int b : L.blocksOfLeg(i)) {
          const ElementBlock& blk = L.blocks()[static_cast<std::size_t>(b)];
          if (blk.kind != ElementKind::Counterweight) continue;
          const int im = blk.offset, ir = blk.offset + 1;  // mass_kg, arm_radius_m
          const double m = x[static_cast<std::size_t>(im)], r = x[static_cast<std::size_t>(ir)];
          f += wi * m * r * r;
          if (grad) {
            (*grad)[static_cast<std::size_t>(im)] += wi * r * r;
            (*grad)[static_cast<std::size_t>(ir)] += 2 * wi * m * r;
          }
          if (hess) {
            hess->push_back({{ir, im}, 2 * wi * r});
            hess->push_back({{ir, ir}, 2 * wi * m});
          }
        }
    if (o_.rms_weight > 0 && !o_.rms_samples.empty()) {
      // rms = sqrt(S / n), S = sum tau^2, tau = (g_max + g_min) / 2 + tau_c.
      const double ts = e_.scales().torque_Nm;
      double S = 0;
      const int count = static_cast<int>(o_.rms_samples.size()) * kLegs;
      std::map<int, double> gS;                       // dS/dx
      std::map<std::pair<int, int>, double> hS;       // d2S/dx dx (i >= j)
      RowDerivatives d;
      for (int j : o_.rms_samples)
        for (int i = 0; i < kLegs; ++i) {
          const PoolSample& s = e_.pool()[static_cast<std::size_t>(j)];
          const Row r{RowKind::TorqueLower, j, i};
          e_.derivatives(r, x.data(), 0.0, hess != nullptr, d);
          // TorqueLower is (t + g_min + tau_c) / Ts: its x-derivatives are tau_c's over Ts.
          const double tau = 0.5 * (s.gravity_max_Nm(i) + s.gravity_min_Nm(i)) + (d.value * ts - s.gravity_min_Nm(i));
          S += tau * tau;
          if (grad || hess)
            for (const auto& [k, v] : d.grad) gS[k] += 2 * tau * v * ts;
          if (hess) {
            for (const auto& [a, va] : d.grad)
              for (const auto& [b, vb] : d.grad)
                if (a >= b) hS[{a, b}] += 2 * va * vb * ts * ts;
            for (const auto& [ij, v] : d.hess) hS[ij] += 2 * tau * v * ts;
          }
        }
      const double rms = std::sqrt(S / count);
      f += o_.rms_weight * rms;
      if (rms > 0) {
        const double c1 = o_.rms_weight / (2 * std::sqrt(S * count));  // d rms / dS
        if (grad)
          for (const auto& [k, v] : gS) (*grad)[static_cast<std::size_t>(k)] += c1 * v;
        if (hess) {
          const double c2 = -o_.rms_weight / (4 * S * std::sqrt(S * count));  // d2 rms / dS2
          for (const auto& [ij, v] : hS) hess->push_back({ij, c1 * v});
          for (const auto& [a, va] : gS)
            for (const auto& [b, vb] : gS)
              if (a >= b) hess->push_back({{a, b}, c2 * va * vb});
        }
      }
    }
    return f;
  }

  // Constraint values and Jacobian, together once per new y (keyed on the values: Ipopt's
  // derivative checker perturbs y without setting new_x).
  void refresh(const double* y) {
    const int n = nt_ + 1;
    if (have_ && std::memcmp(y, y_.data(), sizeof(double) * static_cast<std::size_t>(n)) == 0) return;
    y_.assign(y, y + n);
    std::vector<double> x;
    toParameters(y, x);
    const double t = y[nt_] * e_.scales().torque_Nm;
    g_.assign(rows_.size(), 0.0);
    jv_.assign(jac_.size(), 0.0);
    e_.derivativesOfRows(rows_, x.data(), t, ds_);
    std::size_t k = 0;
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      const RowDerivatives& d = ds_[r];
      g_[r] = d.value;
      for (const auto& [idx, v] : d.grad) {
        const int p = pos_[static_cast<std::size_t>(idx)];
        if (p >= 0) jv_[k++] = v * span_[static_cast<std::size_t>(p)];
      }
      if (d.dt != 0) jv_[k++] = d.dt * e_.scales().torque_Nm;
    }
    have_ = true;
  }

 public:
  bool startMultipliers(double* z_lo, double* z_hi, double* lambda) const override {
    if (ws_.z_lo.size() != static_cast<std::size_t>(nt_ + 1) || ws_.lambda.empty()) return false;
    for (int j = 0; j <= nt_; ++j) {
      z_lo[j] = ws_.z_lo[static_cast<std::size_t>(j)];
      z_hi[j] = ws_.z_hi[static_cast<std::size_t>(j)];
    }
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      const auto it = ws_.lambda.find(rows_[r]);
      lambda[r] = it == ws_.lambda.end() ? 0.0 : it->second;  // a new row starts inactive
    }
    return true;
  }
  void finalMultipliers(const double* z_lo, const double* z_hi, const double* lambda) override {
    ws_.z_lo.assign(z_lo, z_lo + nt_ + 1);
    ws_.z_hi.assign(z_hi, z_hi + nt_ + 1);
    ws_.lambda.clear();
    for (std::size_t r = 0; r < rows_.size(); ++r) ws_.lambda[rows_[r]] = lambda[r];
  }

 private:
  const RowEvaluator& e_;
  WorkingSet& ws_;
  const std::vector<Row>& rows_;
  const ExchangeOptions& o_;
  std::vector<double> x_;  // fixed parameters' values (and the start)
  std::vector<int> pos_, free_;
  std::vector<double> lo_, span_;
  int nt_ = 0;
  std::vector<std::pair<int, int>> jac_, hess_;
  std::vector<int> row_nnz_, hidx_;
  std::vector<double> y_, g_, jv_, y0_;
  std::vector<RowDerivatives> ds_;
  bool have_ = false;
  static constexpr double kProximal = 1e-7;
};

// The smallest t satisfying the working set's torque rows at x.
double feasibleT(const RowEvaluator& e, const WorkingSet& ws, const double* x) {
  double t = 0;
  for (const Row& r : ws.rows)
    if (isTorqueRow(r.kind)) {
      // value = (t - upper) / Ts or (t + lower) / Ts: zero at t = upper or -lower.
      const double v0 = e.value(r, x, 0.0) * e.scales().torque_Nm;
      t = std::max(t, -v0);
    }
  return t;
}

}  // namespace

// A row with this much slack (scaled units: 5 % of the torque scale, or of the length scale) is
// far from active.
constexpr double kDropSlack = 0.05;

ExchangeResult exchangeIpopt(const RowEvaluator& e, WorkingSet& ws, const std::vector<double>& x0, const ExchangeOptions& o) {
  ExchangeResult res;
  res.x = x0;
  const ParameterLayout& L = e.layout();
  bool any_free = false;
  for (int k = 0; k < L.size(); ++k) any_free = any_free || L.free(k);
  if (!any_free) {
    res.t_Nm = poolPeak(e, res.x.data(), o.threads);
    res.solver_status = "no_free_parameters";
    return res;
  }
  const std::size_t add = static_cast<std::size_t>(std::max(8, 2 * (L.size() + 1)));
  for (int round = 0; round < o.max_rounds; ++round) {
    throwIfInterrupted();
    ++res.rounds;
    WorkingSetProgram prog(e, ws, res.x, o);
    std::vector<double> y;
    const double t0 = feasibleT(e, ws, res.x.data());
    prog.fromParameters(res.x, t0 * (1 + 1e-6) + 1e-12 * e.scales().torque_Nm, y);
    prog.setStart(y);
    IpoptSettings is = o.ipopt;
    if (round > 0) {  // the derivative test and its log belong to the first solve only
      is.derivative_test = false;
      is.output_file.clear();
    }
    // A warm start (the last solve's point and multipliers) when there is one to continue.
    if ((round > 0 || o.warm) && !ws.lambda.empty()) is.warm_start = true;
    const std::vector<double> y_start = y;
    IpoptOutcome out = solveWithIpopt(prog, y, is);
    res.iterations += out.iterations;
    if (is.warm_start && !(out.acceptable() || out.status_name == "Maximum_Iterations_Exceeded")) {
      // The warm start can stall on the bounds; the cold one is the reference.
      is.warm_start = false;
      ws.lambda.clear();
      y = y_start;
      out = solveWithIpopt(prog, y, is);
      res.iterations += out.iterations;
    }
    // A solve that ran out of iterations at a point that holds every held row stands: a fresh
    // barrier from there first pushes the point off its bounds, and on the shipped designs such
    // continuations ended higher, not lower (docs/optimise.md section 5.2). One that stopped
    // outside a held row continues from where it stopped (a fresh barrier) until it holds, twice
    // at most.
    auto holdsHeldRows = [&](const std::vector<double>& yy) {
      std::vector<double> yc = yy, xc;
      for (std::size_t j = 0; j + 1 < yc.size(); ++j) yc[j] = std::max(0.0, std::min(1.0, yc[j]));
      prog.toParameters(yc.data(), xc);
      if (!std::all_of(xc.begin(), xc.end(), [](double v) { return std::isfinite(v); })) return false;
      const double tc = feasibleT(e, ws, xc.data());
      for (const Row& r : ws.rows)
        if (!isTorqueRow(r.kind) && e.value(r, xc.data(), tc) < -o.tol) return false;
      return true;
    };
    for (int again = 0; again < 2 && out.status_name == "Maximum_Iterations_Exceeded" && !holdsHeldRows(y); ++again) {
      is.warm_start = false;
      out = solveWithIpopt(prog, y, is);
      res.iterations += out.iterations;
    }
    res.solver_status = out.status_name;
    throwIfInterrupted();  // Ipopt stops at once on a signal (User_Requested_Stop)
    // A solve that ends at its iteration limit or at an acceptable level still returns a point;
    // it counts when every held row holds there (checked below), since only optimality is in doubt.
    const bool usable_stop = out.acceptable() || out.status_name == "Maximum_Iterations_Exceeded";
    if (!usable_stop) {
      res.status = ExchangeStatus::SolverFailed;
      res.message = "Ipopt stopped with " + out.status_name + " in exchange round " + std::to_string(round + 1);
      return res;
    }
    for (int j = 0; j + 1 < static_cast<int>(y.size()); ++j) y[static_cast<std::size_t>(j)] = std::max(0.0, std::min(1.0, y[static_cast<std::size_t>(j)]));
    std::vector<double> x;
    prog.toParameters(y.data(), x);
    if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); })) {
      res.status = ExchangeStatus::SolverFailed;
      res.solver_status = "Invalid_Number_Detected";
      res.message = "the solver returned non-finite parameters";
      return res;
    }
    res.x = x;
    // The peak over the working set at these parameters (torque rows hold by construction).
    const double t = feasibleT(e, ws, x.data());
    res.t_Nm = t;
    // Held limit rows must hold: a solve that leaves one violated is not accepted.
    for (const Row& r : ws.rows)
      if (!isTorqueRow(r.kind)) {
        const double v = e.value(r, x.data(), t);
        if (v < -o.tol) {
          res.status = ExchangeStatus::DidNotConverge;
          res.message = std::string("a held ") + toString(r.kind) + " row is still violated by " + std::to_string(-v) +
                        " (scaled) after the solve (" + out.status_name + ")";
          return res;
        }
      }
    const auto viol = scanViolations(e, x.data(), t, o.tol, add, o.threads);
    if (viol.empty()) return res;
    // Rows far from active leave the working set (about n + 1 rows are active at a minimax
    // optimum, and Ipopt's cost grows with every row it holds); they return if they come to fail.
    // Rows added in the last two rounds stay, so the set cannot cycle.
    {
      std::vector<Row> keep;
      for (std::size_t k = 0; k < ws.rows.size(); ++k) {
        const Row& r = ws.rows[k];
        const double v = e.value(r, x.data(), t);
        const bool recent = k + 2 * add >= ws.rows.size();
        if (recent || v < kDropSlack) keep.push_back(r);
        else ws.held.erase(r);
      }
      ws.rows = keep;
    }
    std::size_t added = 0;
    for (const auto& [v, r] : viol)
      if (ws.add(r)) ++added;
    if (added == 0) {
      res.status = ExchangeStatus::DidNotConverge;
      res.message = "violated rows are all held already";
      return res;
    }
  }
  res.status = ExchangeStatus::DidNotConverge;
  res.message = "no convergence in " + std::to_string(o.max_rounds) + " exchange rounds";
  return res;
}

}  // namespace counterpoise
