#pragma once
/// A farm of MPI ranks that evaluates a study's requests: rank 0 runs the study (search, cache,
/// keys, closures) and sends every evaluation it needs to a free slot of a worker rank; the workers
/// hold the same study and answer with study::serve_request. One dispatcher thread on rank 0 makes
/// every MPI call there (MPI_THREAD_SERIALIZED); the search's threads only queue requests and wait.
/// Scheduling is dynamic: a request goes to a free slot as soon as there is one, in arrival order.
///
/// Messages are small byte buffers (MPI_BYTE) in the host's byte order: every rank must run the
/// same build on the same architecture, which the workers' hello (protocol version and study
/// fingerprint) checks. Without MPI at build time (FGS_HAVE_MPI undefined) everything here but the
/// wire format, the launch detection and the fingerprint throws "this build has no MPI".
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "search/problem.hpp"
#include "study/run.hpp"
#include "study/study.hpp"

namespace fgs::study {

/// True if this build was compiled with MPI.
bool mpi_available();

/// What the environment says about an MPI launch, read before MPI is initialised.
struct MpiLaunch {
  bool launched = false;  ///< a launcher's variables are set (mpirun, srun, mpiexec.hydra)
  int size = 0;           ///< the world size the launcher announced (0: not announced)
  int rank = -1;          ///< this process's rank if announced
  std::string variable;   ///< the variable that told, e.g. "OMPI_COMM_WORLD_SIZE=3" (for messages)
};
/// Launch detection from the variables of Open MPI (OMPI_COMM_WORLD_*), PMI (PMI_SIZE, PMI_RANK:
/// MPICH, Intel MPI, srun --mpi=pmi2), PMIx (PMIX_RANK: srun --mpi=pmix) and, failing those, an
/// srun step of more than one task (SLURM_STEP_NUM_TASKS, SLURM_PROCID); `getenv` is injectable
/// for tests.
MpiLaunch detect_mpi_launch(const std::function<const char*(const char*)>& getenv);
/// The same from this process's environment.
MpiLaunch detect_mpi_launch();

/// Text that differs between two studies whose requests could be answered differently: model
/// version, defect, objectives, constraints, fidelities and seeds, base design, closure panels,
/// variables and reference designs. Workers must hold the study rank 0 holds.
std::string study_fingerprint(const Study& study);

/// Wire format of the farm's messages (exposed for tests). Decoders return nullopt for a buffer
/// that is not a complete message of their kind.
namespace wire {
inline constexpr std::uint32_t kProtocol = 1;  ///< changed with any change of the format below
/// A worker's announcement: whether it could load the study, its fingerprint (or the error), and
/// how many requests it evaluates at once.
struct Hello {
  std::uint32_t protocol = kProtocol;
  bool ok = false;
  std::string text;  ///< study_fingerprint when ok, else the worker's error message
  int slots = 1;
};
std::string encode(const Hello& hello);
std::optional<Hello> decode_hello(const std::string& bytes);
std::string encode(std::uint64_t id, const EvaluationRequest& request);
std::optional<std::pair<std::uint64_t, EvaluationRequest>> decode_request(const std::string& bytes);
std::string encode(std::uint64_t id, const search::Outcome& outcome);
std::optional<std::pair<std::uint64_t, search::Outcome>> decode_outcome(const std::string& bytes);
std::string encode_stop();
bool is_stop(const std::string& bytes);
}  // namespace wire

/// MPI for this process: MPI_Init_thread at MPI_THREAD_SERIALIZED (throws std::runtime_error if the
/// library offers less, or this build has no MPI), MPI_Finalize in finalize() or the destructor.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// MPI_Finalize now (idempotent).
  void finalize();
  /// MPI_Abort of the whole job with `code` (the last resort when ranks cannot be stopped cleanly).
  [[noreturn]] static void abort(int code);

 private:
  int rank_ = 0, size_ = 1;
  bool finalized_ = false;
};

/// Counters of rank 0's side of a farm.
struct FarmStats {
  long requests = 0;        ///< requests answered
  double round_trip_s = 0;  ///< sum over requests of queueing + transfer + evaluation [s]
  double worker_s = 0;      ///< sum of the workers' own evaluation times (Outcome::time_s) [s]
};

/// Rank 0's side: the handshake with every worker, the dispatcher thread, the stop.
class FarmMaster {
 public:
  /// Collect every worker's hello. If `rank0_error` is set (rank 0 could not load the study), or a
  /// worker could not load it, holds another study (fingerprint differs) or speaks another
  /// protocol, stops every worker and rethrows rank 0's own error, or throws core::InputError
  /// naming the worker's rank. Otherwise starts the dispatcher.
  FarmMaster(MpiSession& session, const std::string& fingerprint,
             std::exception_ptr rank0_error = nullptr);
  /// Stops the farm if stop() was not called (an exception on rank 0).
  ~FarmMaster();
  FarmMaster(const FarmMaster&) = delete;
  FarmMaster& operator=(const FarmMaster&) = delete;

  /// Evaluate `request` on a free worker slot; blocks until the outcome is back. Thread-safe.
  /// Throws std::runtime_error once the farm has stopped (never an outcome the journal would keep).
  search::Outcome evaluate(const EvaluationRequest& request);
  /// evaluate() as a RunOptions::remote hook (valid while this farm lives).
  RemoteEvaluateFn remote();
  /// Worker ranks and their slots (requests evaluated at once) in all.
  int workers() const;
  int slots() const;
  /// Tell every worker to finish and join the dispatcher (idempotent). Called once the run needs no
  /// more evaluations; a worker still evaluating when it gets the stop exits at once.
  void stop();
  FarmStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What a worker does with a request (study::serve_request in fgscaffold, a stand-in in
/// benchmarks). Called from the worker's slot threads at once; an exception becomes an infeasible
/// outcome with the reason.
using RequestHandler = std::function<search::Outcome(const EvaluationRequest&)>;

/// A worker rank's side: send the hello (`hello.ok` false: rank 0 will stop the farm), then
/// evaluate requests on `hello.slots` threads (one OpenMP thread each, as evaluations nest in the
/// threaded run) until rank 0 says stop. A stop that arrives while evaluations still run (an error
/// on rank 0) finalises MPI and exits the process with status 0 at once. Workers leave the job's
/// exit status to rank 0: a worker ending non-zero first would make the launcher kill rank 0
/// before it reports why.
void serve_farm(MpiSession& session, const wire::Hello& hello, const RequestHandler& handler);

}  // namespace fgs::study
