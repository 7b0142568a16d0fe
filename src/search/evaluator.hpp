#pragma once
/// The one place the search calls the caller's function: cache look-up, evaluation, timing, counting
/// and a cooperative stop flag. Shared by every driver and safe to call from several threads.
#include <atomic>
#include <condition_variable>
#include <map>
#include <set>
#include <string>
#include <functional>
#include <memory>
#include <mutex>
#include <span>

#include "search/cache.hpp"
#include "search/problem.hpp"

namespace fgs::search {

/// Called after every evaluation (fresh or cached), serialised by a mutex.
using RecordFn = std::function<void(const Record&)>;

class Evaluator {
 public:
  /// `cache` may be null (an in-memory cache is used). `problem` and `cache` must outlive this.
  Evaluator(const Problem& problem, EvaluationCache* cache);
  /// Evaluate x (or fetch it from the cache). An outcome of the wrong size is turned into a failed
  /// evaluation with the reason. Exceptions from the caller's function propagate. A point whose
  /// evaluation is already running on another thread (e.g. two anchors starting from the same point)
  /// waits for that result instead of evaluating it twice; it counts as a cache hit.
  Record evaluate(std::span<const double> x, int task);
  /// Fresh evaluations of the caller's function / cache hits so far.
  long evaluations() const { return evaluations_.load(); }
  long cache_hits() const { return hits_.load(); }
  /// Ask every running driver to stop at its next evaluation.
  void request_stop() { stop_.store(true); }
  bool stop_requested() const { return stop_.load(); }
  void set_observer(RecordFn observer) { observer_ = std::move(observer); }
  const Problem& problem() const { return problem_; }

 private:
  const Problem& problem_;
  EvaluationCache* cache_;
  std::unique_ptr<MemoryCache> own_cache_;
  std::atomic<long> evaluations_{0}, hits_{0};
  std::atomic<bool> stop_{false};
  RecordFn observer_;
  std::mutex observer_mutex_;
  std::mutex flight_mutex_;
  std::condition_variable flight_done_;
  std::set<std::string> in_flight_;  ///< keys being evaluated now
};

}  // namespace fgs::search
