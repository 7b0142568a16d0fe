#include "search/evaluator.hpp"

#include <chrono>
#include <optional>

namespace fgs::search {

Evaluator::Evaluator(const Problem& problem, EvaluationCache* cache)
    : problem_(problem), cache_(cache) {
  if (!cache_) {
    own_cache_ = std::make_unique<MemoryCache>();
    cache_ = own_cache_.get();
  }
}

Record Evaluator::evaluate(std::span<const double> x, int task) {
  Record record;
  record.x.assign(x.begin(), x.end());
  record.task = task;
  const std::string key = problem_.key ? problem_.key(x) : default_key(x);
  std::optional<Outcome> hit;
  {
    // Claim the key, or wait while another thread evaluates it (its result is then in the cache).
    std::unique_lock lock(flight_mutex_);
    flight_done_.wait(lock, [&] { return !in_flight_.count(key); });
    hit = cache_->find(key);
    if (!hit) in_flight_.insert(key);
  }
  // Releases the claim however the evaluation ends (an exception included).
  struct Release {
    Evaluator* self;
    const std::string* key;
    ~Release() {
      if (!key) return;
      {
        std::lock_guard lock(self->flight_mutex_);
        self->in_flight_.erase(*key);
      }
      self->flight_done_.notify_all();
    }
  } release{this, hit ? nullptr : &key};
  if (hit) {
    record.outcome = std::move(*hit);
    record.cached = true;
    hits_.fetch_add(1);
  } else {
    const auto start = std::chrono::steady_clock::now();
    record.outcome = problem_.evaluate(x);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (record.outcome.time_s <= 0) record.outcome.time_s = elapsed;
    if (record.outcome.ok && (record.outcome.objectives.size() != problem_.objective_count ||
                              record.outcome.constraints.size() != problem_.constraint_count)) {
      record.outcome.ok = false;
      record.outcome.reason = "evaluation returned " +
                              std::to_string(record.outcome.objectives.size()) + " objectives and " +
                              std::to_string(record.outcome.constraints.size()) +
                              " constraints, expected " + std::to_string(problem_.objective_count) +
                              " and " + std::to_string(problem_.constraint_count);
    }
    evaluations_.fetch_add(1);
    cache_->store(key, record.outcome);
  }
  if (observer_) {
    std::lock_guard lock(observer_mutex_);
    observer_(record);
  }
  return record;
}

}  // namespace fgs::search
