#include "study/mpi_farm.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <future>
#include <list>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <vector>

#include "core/error.hpp"
#include "core/fingerprint.hpp"
#include "study/candidates.hpp"

#ifdef FGS_HAVE_MPI
#include <mpi.h>
#endif

namespace fgs::study {

bool mpi_available() {
#ifdef FGS_HAVE_MPI
  return true;
#else
  return false;
#endif
}

MpiLaunch detect_mpi_launch(const std::function<const char*(const char*)>& getenv) {
  MpiLaunch launch;
  auto number = [](const char* text) {
    char* end = nullptr;
    const long v = std::strtol(text, &end, 10);
    return end != text && *end == '\0' && v >= 0 && v < (1L << 30) ? static_cast<int>(v) : -1;
  };
  for (const auto& [size_var, rank_var] :
       {std::pair{"OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_RANK"},
        std::pair{"PMI_SIZE", "PMI_RANK"}, std::pair{"", "PMIX_RANK"}}) {
    const char* size = *size_var ? getenv(size_var) : nullptr;
    const char* rank = getenv(rank_var);
    if (!size && !rank) continue;
    launch.launched = true;
    if (size && number(size) >= 0) launch.size = number(size);
    if (rank && number(rank) >= 0) launch.rank = number(rank);
    launch.variable =
        size ? std::string(size_var) + "=" + size : std::string(rank_var) + "=" + rank;
    return launch;
  }
  // An srun step of several tasks without an MPI plugin (no PMI variables): each task would start
  // MPI as a lone rank; it counts as a launch so that the ranks' disagreement is reported.
  if (const char* tasks = getenv("SLURM_STEP_NUM_TASKS"); tasks && number(tasks) > 1) {
    launch.launched = true;
    launch.size = number(tasks);
    if (const char* id = getenv("SLURM_PROCID"); id && number(id) >= 0) launch.rank = number(id);
    launch.variable = std::string("SLURM_STEP_NUM_TASKS=") + tasks;
  }
  return launch;
}

MpiLaunch detect_mpi_launch() {
  return detect_mpi_launch([](const char* name) { return std::getenv(name); });
}

std::string study_fingerprint(const Study& study) {
  core::Fingerprint f;
  f.add("model_version", study.model_version.c_str());
  // Defect, objectives, constraints, fidelity, seeds and the base design, as in every cache key.
  f.add("search", study_cache_key(study, &study.base, {}, study.fidelity).c_str());
  if (study.final_fidelity)
    f.add("final", study_cache_key(study, &study.base, {}, *study.final_fidelity).c_str());
  f.add("closure_panels", study.closure_panels);
  for (const auto& v : study.variables)
    f.add("variable", v.key.c_str()).add("lower", v.lower).add("upper", v.upper);
  for (const auto& r : study.references)
    f.add("reference", r.label.c_str()).add("design", geometry::fingerprint(r.design).c_str());
  return core::stable_hash128(f.text());
}

// -------------------------------------------------------------------------------------------------
// Wire format: a kind byte, then fixed-size fields in host byte order and length-prefixed strings.

namespace wire {
namespace {

enum Kind : char { kHelloKind = 'H', kRequestKind = 'Q', kOutcomeKind = 'O', kStopKind = 'S' };

class Writer {
 public:
  explicit Writer(char kind) { bytes_.push_back(kind); }
  template <class T>
  Writer& put(T v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.append(p, sizeof v);
    return *this;
  }
  Writer& put_string(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    bytes_ += s;
    return *this;
  }
  Writer& put_doubles(const std::vector<double>& v) {
    put(static_cast<std::uint32_t>(v.size()));
    for (double d : v) put(d);
    return *this;
  }
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, char kind)
      : bytes_(bytes), ok_(!bytes.empty() && bytes[0] == kind), at_(1) {}
  template <class T>
  T get() {
    T v{};
    if (!ok_ || bytes_.size() - at_ < sizeof v) {
      ok_ = false;
      return v;
    }
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint32_t>();
    if (!ok_ || bytes_.size() - at_ < n) {
      ok_ = false;
      return {};
    }
    std::string s = bytes_.substr(at_, n);
    at_ += n;
    return s;
  }
  std::vector<double> get_doubles() {
    const auto n = get<std::uint32_t>();
    if (!ok_ || (bytes_.size() - at_) / sizeof(double) < n) {
      ok_ = false;
      return {};
    }
    std::vector<double> v(n);
    for (auto& d : v) d = get<double>();
    return v;
  }
  /// Every field read and nothing left over.
  bool complete() const { return ok_ && at_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  bool ok_;
  std::size_t at_;
};

}  // namespace

std::string encode(const Hello& hello) {
  return Writer(kHelloKind)
      .put(hello.protocol)
      .put(static_cast<std::uint8_t>(hello.ok))
      .put(static_cast<std::int32_t>(hello.slots))
      .put_string(hello.text)
      .take();
}

std::optional<Hello> decode_hello(const std::string& bytes) {
  Reader r(bytes, kHelloKind);
  Hello h;
  h.protocol = r.get<std::uint32_t>();
  h.ok = r.get<std::uint8_t>() != 0;
  h.slots = r.get<std::int32_t>();
  h.text = r.get_string();
  if (!r.complete()) return std::nullopt;
  return h;
}

std::string encode(std::uint64_t id, const EvaluationRequest& request) {
  return Writer(kRequestKind)
      .put(id)
      .put(static_cast<std::int32_t>(request.fidelity))
      .put(static_cast<std::int32_t>(request.reference))
      .put_doubles(request.x)
      .put(request.closure_value)
      .put(request.closure_model_offset)
      .take();
}

std::optional<std::pair<std::uint64_t, EvaluationRequest>> decode_request(
    const std::string& bytes) {
  Reader r(bytes, kRequestKind);
  const auto id = r.get<std::uint64_t>();
  EvaluationRequest request;
  request.fidelity = r.get<std::int32_t>();
  request.reference = r.get<std::int32_t>();
  request.x = r.get_doubles();
  request.closure_value = r.get<double>();
  request.closure_model_offset = r.get<double>();
  if (!r.complete()) return std::nullopt;
  return std::make_pair(id, std::move(request));
}

std::string encode(std::uint64_t id, const search::Outcome& outcome) {
  return Writer(kOutcomeKind)
      .put(id)
      .put(static_cast<std::uint8_t>(outcome.ok))
      .put(outcome.time_s)
      .put_doubles(outcome.objectives)
      .put_doubles(outcome.constraints)
      .put_string(outcome.reason)
      .take();
}

std::optional<std::pair<std::uint64_t, search::Outcome>> decode_outcome(const std::string& bytes) {
  Reader r(bytes, kOutcomeKind);
  const auto id = r.get<std::uint64_t>();
  search::Outcome outcome;
  outcome.ok = r.get<std::uint8_t>() != 0;
  outcome.time_s = r.get<double>();
  outcome.objectives = r.get_doubles();
  outcome.constraints = r.get_doubles();
  outcome.reason = r.get_string();
  if (!r.complete()) return std::nullopt;
  return std::make_pair(id, std::move(outcome));
}

std::string encode_stop() { return Writer(kStopKind).take(); }

bool is_stop(const std::string& bytes) { return Reader(bytes, kStopKind).complete(); }

}  // namespace wire

#ifdef FGS_HAVE_MPI

namespace {

/// An infeasible outcome with `reason`.
search::Outcome failed(std::string reason) {
  search::Outcome out;
  out.ok = false;
  out.reason = std::move(reason);
  return out;
}

/// Idle wait of the polling loops: starts short (a reply that is already on its way is seen within
/// microseconds) and doubles up to 1 ms, so an idle rank costs next to no CPU.
class Backoff {
 public:
  std::chrono::microseconds next() {
    const auto d = delay_;
    delay_ = std::min(delay_ * 2, std::chrono::microseconds(1000));
    return d;
  }
  void reset() { delay_ = std::chrono::microseconds(20); }

 private:
  std::chrono::microseconds delay_{20};
};

enum Tag : int { kHelloTag = 1, kRequestTag = 2, kOutcomeTag = 3, kStopTag = 4 };

void send(const std::string& bytes, int dest, int tag) {
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
}

/// Receive a message that MPI_Iprobe reported.
std::string receive(const MPI_Status& probed) {
  int count = 0;
  MPI_Get_count(&probed, MPI_BYTE, &count);
  std::string bytes(static_cast<std::size_t>(count), '\0');
  MPI_Recv(bytes.data(), count, MPI_BYTE, probed.MPI_SOURCE, probed.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  return bytes;
}

/// Wait (polling with backoff, so a waiting rank does not spin a core) for a message from `source`
/// with `tag` (either may be MPI_ANY_*), and receive it.
std::string receive_from(int source, int tag, MPI_Status* status) {
  Backoff backoff;
  while (true) {
    int flag = 0;
    MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, status);
    if (flag) return receive(*status);
    std::this_thread::sleep_for(backoff.next());
  }
}

std::exception_ptr stopped_error() {
  return std::make_exception_ptr(
      std::runtime_error("the MPI farm was asked for an evaluation after it stopped"));
}

[[noreturn]] void protocol_failure(const std::string& what) {
  std::fprintf(stderr, "error: MPI farm: %s\n", what.c_str());
  std::fflush(stderr);
  MpiSession::abort(1);
}

}  // namespace

MpiSession::MpiSession() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) throw std::runtime_error("MPI is already initialised in this process");
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw std::runtime_error("the MPI library offers no MPI_THREAD_SERIALIZED support");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() { finalize(); }

void MpiSession::finalize() {
  if (finalized_) return;
  finalized_ = true;
  MPI_Finalize();
}

void MpiSession::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

// -------------------------------------------------------------------------------------------------
// Rank 0.

struct FarmMaster::Impl {
  struct Job {
    std::uint64_t id = 0;
    std::string bytes;
    std::promise<search::Outcome> promise;
    std::chrono::steady_clock::time_point queued;
  };

  MpiSession& session;
  std::vector<int> free_slots;  ///< per rank (index 0 unused)
  int total_slots = 0;
  std::thread dispatcher;

  std::mutex mutex;  ///< guards the fields below
  std::condition_variable wake;
  std::deque<std::unique_ptr<Job>> incoming;
  bool stopping = false, stopped = false;
  std::uint64_t next_id = 1;
  FarmStats stats;

  explicit Impl(MpiSession& s) : session(s), free_slots(s.size(), 0) {}

  void stop_workers() {
    const std::string bytes = wire::encode_stop();
    for (int r = 1; r < session.size(); ++r) send(bytes, r, kStopTag);
  }

  /// The dispatcher thread: every MPI call of rank 0 while the farm runs.
  void run() {
    std::deque<std::unique_ptr<Job>> queue;  // arrival order
    std::unordered_map<std::uint64_t, std::pair<int, std::unique_ptr<Job>>> in_flight;
    Backoff backoff;
    while (true) {
      bool active = false, stop_now = false;
      {
        std::unique_lock lock(mutex);
        wake.wait_for(lock, backoff.next(), [&] { return !incoming.empty() || stopping; });
        while (!incoming.empty()) {
          queue.push_back(std::move(incoming.front()));
          incoming.pop_front();
        }
        stop_now = stopping;
      }
      if (stop_now) {
        // The run stops the farm once it needs no more evaluations, so nothing waits here. Should a
        // request still wait, it gets an exception, never an outcome the journal would keep.
        for (auto& job : queue) job->promise.set_exception(stopped_error());
        for (auto& [id, entry] : in_flight) entry.second->promise.set_exception(stopped_error());
        stop_workers();
        return;
      }
      // Dispatch: the oldest request to the worker with the most free slots.
      while (!queue.empty()) {
        const auto best = std::max_element(free_slots.begin() + 1, free_slots.end());
        if (best == free_slots.end() || *best == 0) break;
        const int worker = static_cast<int>(best - free_slots.begin());
        std::unique_ptr<Job> job = std::move(queue.front());
        queue.pop_front();
        send(job->bytes, worker, kRequestTag);
        --free_slots[worker];
        const std::uint64_t id = job->id;
        in_flight.emplace(id, std::make_pair(worker, std::move(job)));
        active = true;
      }
      // Collect every outcome that has arrived.
      while (true) {
        int flag = 0;
        MPI_Status status;
        MPI_Iprobe(MPI_ANY_SOURCE, kOutcomeTag, MPI_COMM_WORLD, &flag, &status);
        if (!flag) break;
        const std::string bytes = receive(status);
        auto decoded = wire::decode_outcome(bytes);
        if (!decoded)
          protocol_failure("rank " + std::to_string(status.MPI_SOURCE) +
                           " sent a malformed outcome");
        auto it = in_flight.find(decoded->first);
        if (it == in_flight.end() || it->second.first != status.MPI_SOURCE)
          protocol_failure("rank " + std::to_string(status.MPI_SOURCE) +
                           " answered a request it was not sent");
        ++free_slots[status.MPI_SOURCE];
        std::unique_ptr<Job> job = std::move(it->second.second);
        in_flight.erase(it);
        const double round_trip =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - job->queued).count();
        {
          std::lock_guard lock(mutex);
          ++stats.requests;
          stats.round_trip_s += round_trip;
          stats.worker_s += decoded->second.time_s;
        }
        job->promise.set_value(std::move(decoded->second));
        active = true;
      }
      if (active) backoff.reset();
    }
  }
};

FarmMaster::FarmMaster(MpiSession& session, const std::string& fingerprint,
                       std::exception_ptr rank0_error)
    : impl_(std::make_unique<Impl>(session)) {
  // The handshake: every worker's hello, in rank order; the first problem is reported.
  std::string problem;
  int problem_rank = 0;
  for (int r = 1; r < session.size(); ++r) {
    MPI_Status status;
    const std::string bytes = receive_from(r, kHelloTag, &status);
    const auto hello = wire::decode_hello(bytes);
    if (problem.empty()) {
      problem_rank = r;
      if (!hello || hello->protocol != wire::kProtocol)
        problem = "runs another build of fgscaffold (the farm protocol differs)";
      else if (!hello->ok)
        problem = "could not load the study: " + hello->text;
      else if (hello->text != fingerprint)
        problem =
            "holds another study than rank 0 (its study, defect or design files differ: every "
            "rank must read the same files)";
      else if (hello->slots < 1)
        problem = "offers no evaluation slots";
    }
    if (hello && hello->slots > 0) {
      impl_->free_slots[r] = hello->slots;
      impl_->total_slots += hello->slots;
    }
  }
  if (rank0_error) {
    impl_->stop_workers();
    impl_->stopped = true;
    std::rethrow_exception(rank0_error);
  }
  if (!problem.empty()) {
    impl_->stop_workers();
    impl_->stopped = true;
    throw core::InputError("MPI rank " + std::to_string(problem_rank), "", "", problem);
  }
  impl_->dispatcher = std::thread([this] { impl_->run(); });
}

FarmMaster::~FarmMaster() { stop(); }

search::Outcome FarmMaster::evaluate(const EvaluationRequest& request) {
  std::future<search::Outcome> result;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopping || impl_->stopped) std::rethrow_exception(stopped_error());
    auto job = std::make_unique<Impl::Job>();
    job->id = impl_->next_id++;
    job->bytes = wire::encode(job->id, request);
    job->queued = std::chrono::steady_clock::now();
    result = job->promise.get_future();
    impl_->incoming.push_back(std::move(job));
  }
  impl_->wake.notify_one();
  return result.get();
}

RemoteEvaluateFn FarmMaster::remote() {
  return [this](const EvaluationRequest& request) { return evaluate(request); };
}

int FarmMaster::workers() const { return impl_->session.size() - 1; }
int FarmMaster::slots() const { return impl_->total_slots; }

void FarmMaster::stop() {
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopping || impl_->stopped) return;
    impl_->stopping = true;
  }
  impl_->wake.notify_one();
  if (impl_->dispatcher.joinable()) impl_->dispatcher.join();
  std::lock_guard lock(impl_->mutex);
  impl_->stopped = true;
}

FarmStats FarmMaster::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

// -------------------------------------------------------------------------------------------------
// Worker ranks.

void serve_farm(MpiSession& session, const wire::Hello& hello, const RequestHandler& handler) {
  send(wire::encode(hello), 0, kHelloTag);
  const std::string rank_name = "rank " + std::to_string(session.rank());
  auto check_stop = [&](const std::string& bytes) {
    if (!wire::is_stop(bytes)) protocol_failure(rank_name + " got a malformed stop");
  };
  if (!hello.ok) {  // rank 0 stops the farm on this hello
    MPI_Status status;
    check_stop(receive_from(0, kStopTag, &status));
    return;
  }

  struct Job {
    std::uint64_t id;
    EvaluationRequest request;
  };
  std::mutex mutex;
  std::condition_variable job_ready, result_ready;
  std::deque<Job> jobs;
  std::deque<std::string> results;  // encoded outcomes to send
  int busy = 0;                     // jobs queued or running
  bool quit = false;

  std::vector<std::thread> slots;
  for (int s = 0; s < hello.slots; ++s)
    slots.emplace_back([&] {
      omp_set_num_threads(1);  // one evaluation per slot, as the threaded run nests them
      while (true) {
        Job job;
        {
          std::unique_lock lock(mutex);
          job_ready.wait(lock, [&] { return quit || !jobs.empty(); });
          if (jobs.empty()) return;
          job = std::move(jobs.front());
          jobs.pop_front();
        }
        const auto start = std::chrono::steady_clock::now();
        search::Outcome out;
        try {
          out = handler(job.request);
        } catch (const std::exception& e) {
          out = failed("evaluation failed on " + rank_name + ": " + e.what());
        } catch (...) {
          out = failed("evaluation failed on " + rank_name + ": unknown exception");
        }
        if (out.time_s <= 0)
          out.time_s =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::string bytes = wire::encode(job.id, out);
        {
          std::lock_guard lock(mutex);
          results.push_back(std::move(bytes));
        }
        result_ready.notify_one();
      }
    });

  // The main thread makes every MPI call: requests in, outcomes out, until the stop.
  std::list<std::pair<MPI_Request, std::string>>
      sending;  // outcomes on their way (stable addresses)
  Backoff backoff;
  while (true) {
    bool active = false;
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      const std::string bytes = receive(status);
      if (status.MPI_TAG == kStopTag) {
        check_stop(bytes);
        break;
      }
      auto decoded = status.MPI_TAG == kRequestTag ? wire::decode_request(bytes) : std::nullopt;
      if (!decoded) protocol_failure(rank_name + " got a malformed request");
      {
        std::lock_guard lock(mutex);
        jobs.push_back({decoded->first, std::move(decoded->second)});
        ++busy;
      }
      job_ready.notify_one();
      active = true;
    }
    std::deque<std::string> out;
    {
      std::unique_lock lock(mutex);
      if (!active && results.empty())
        result_ready.wait_for(lock, backoff.next(), [&] { return !results.empty(); });
      out.swap(results);
      busy -= static_cast<int>(out.size());
    }
    // Non-blocking sends: this rank keeps receiving while an outcome waits for rank 0, so neither
    // side can block the other whatever the message sizes.
    for (auto& bytes : out) {
      sending.emplace_back();
      sending.back().second = std::move(bytes);
      const std::string& b = sending.back().second;
      MPI_Isend(b.data(), static_cast<int>(b.size()), MPI_BYTE, 0, kOutcomeTag, MPI_COMM_WORLD,
                &sending.back().first);
    }
    std::erase_if(sending, [](auto& s) {
      int done = 0;
      MPI_Test(&s.first, &done, MPI_STATUS_IGNORE);
      return done != 0;
    });
    if (active || !out.empty()) backoff.reset();
  }
  // Normally rank 0 has taken every outcome; give the last sends a moment to complete.
  for (int i = 0; i < 1000 && !sending.empty(); ++i) {
    std::erase_if(sending, [](auto& s) {
      int done = 0;
      MPI_Test(&s.first, &done, MPI_STATUS_IGNORE);
      return done != 0;
    });
    if (!sending.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }

  bool running;
  {
    std::lock_guard lock(mutex);
    running = busy > 0;
    quit = true;
  }
  if (running || !sending.empty()) {
    // Stopped with evaluations under way (an error on rank 0): their results are not wanted. An
    // outcome rank 0 will never receive would hold MPI_Finalize up, so then exit without it.
    if (sending.empty()) session.finalize();
    std::fflush(nullptr);
    std::_Exit(0);
  }
  job_ready.notify_all();
  for (auto& t : slots) t.join();
}

#else  // no MPI in this build

namespace {
[[noreturn]] void no_mpi() { throw std::runtime_error("this build has no MPI"); }
}  // namespace

MpiSession::MpiSession() { no_mpi(); }
MpiSession::~MpiSession() = default;
void MpiSession::finalize() {}
void MpiSession::abort(int code) { std::_Exit(code); }

struct FarmMaster::Impl {};
FarmMaster::FarmMaster(MpiSession&, const std::string&, std::exception_ptr) { no_mpi(); }
FarmMaster::~FarmMaster() = default;
search::Outcome FarmMaster::evaluate(const EvaluationRequest&) { no_mpi(); }
RemoteEvaluateFn FarmMaster::remote() { no_mpi(); }
int FarmMaster::workers() const { return 0; }
int FarmMaster::slots() const { return 0; }
void FarmMaster::stop() {}
FarmStats FarmMaster::stats() const { return {}; }
void serve_farm(MpiSession&, const wire::Hello&, const RequestHandler&) { no_mpi(); }

#endif

}  // namespace fgs::study
