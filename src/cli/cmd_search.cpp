// fgscaffold search <study.toml>: the gradient profile that best meets the study's first objective
// under its constraints (NLopt; the algorithm and budget come from the study's [search] table).
//
//   fgscaffold search designs/studies/femur_axial.toml            most ingrowth, peak <= 100 MPa
//   fgscaffold search designs/studies/femur_axial.toml --no-final --out results/axial-search
//
// Steps: 1 read the study and its defect (strict), 2 each candidate: porosity closure (a design that
// cannot be closed is infeasible and recorded), coupled FE + regeneration at the study's fidelity,
// named objectives and constraints, 3 NLopt search with every evaluation cached in <out>.cache (a
// rerun or an interrupted run re-evaluates nothing), 4 the best design re-evaluated at the final
// fidelity, 5 history.csv, best.csv, designs/best_00.toml, summary.json, manifest.json.
//
// On a cluster (`mpirun -np N fgscaffold search|pareto study.toml`, or `--mpi`): rank 0 runs the
// study and keeps the cache, the other ranks evaluate its requests (study/mpi_farm.hpp and
// docs/cluster.md).
#include <omp.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "cli/command.hpp"
#include "cli/progress.hpp"
#include "cli/study_command.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/stop.hpp"
#include "io/report.hpp"
#include "io/run_folder.hpp"
#include "io/study_io.hpp"
#include "search/cache.hpp"
#include "study/candidates.hpp"
#include "study/mpi_farm.hpp"
#include "study/run.hpp"

namespace fgs::cli {

namespace {
const char* const kMpiFlagHelp =
    "evaluate on MPI ranks: rank 0 runs the study, the others evaluate (implied when started by "
    "mpirun or srun)";

/// The study of common.input and the defect and design files it names, checked against each other
/// by the reader (every rank of a farm loads it the same way). With --seed S, each fidelity's n seeds
/// become S, S + 1, ..., S + n - 1 (as evaluate's replicates); without it, the study file's.
study::Study load_checked_study(const CommonOptions& common, bool no_final) {
  study::Study study = io::load_study(common.input);
  if (no_final) study.final_fidelity.reset();
  return common.seed_given ? study::with_seeds_from(std::move(study), common.seed) : study;
}

/// SIGINT / SIGTERM during a study: the search's evaluations run inside parallel loops that cannot be
/// unwound, and every completed evaluation is already a flushed record of the journal. So a watcher
/// polls for the stop request on a thread of its own and hands the signal to `on_stop`, which seals
/// what it owns, says how to resume and ends the process; the evaluations in flight are dropped and
/// the run folder, written only at the end, is not started. The same command resumes from the
/// journal. A second signal ends the process at once (core::install_stop_handlers).
class StopWatch {
 public:
  explicit StopWatch(std::function<void(int)> on_stop)
      : thread_([this, on_stop = std::move(on_stop)] {
          while (!done_.load()) {
            if (const int sig = core::stop_signal(); sig != 0) {
              on_stop(sig);
              std::fflush(stderr);
              std::_Exit(128 + sig);
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
          }
        }) {}
  StopWatch(const StopWatch&) = delete;
  StopWatch& operator=(const StopWatch&) = delete;
  ~StopWatch() {
    done_.store(true);
    thread_.join();
  }

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

const char* signal_name(int sig) { return sig == SIGINT ? "SIGINT" : "SIGTERM"; }

/// Run `study` in this process (evaluations on its threads, or on `farm`'s workers), with the cache
/// and the run folder of this process.
int run_here(const CommonOptions& common, const study::Study& study, bool pareto,
             const std::string& cache_option, study::FarmMaster* farm) {
  // The evaluation cache: every evaluation of every run of this study, appended as it completes.
  const std::filesystem::path out_dir = common.run_dir();
  const std::filesystem::path cache_path =
      cache_option.empty() ? std::filesystem::path(out_dir.string() + ".cache")
                           : std::filesystem::path(cache_option);
  // Held to the end: a second study on this run folder or on this journal is refused, so two
  // processes never interleave records.
  const io::RunLock folder_lock(out_dir);
  const io::RunLock journal_lock(cache_path, "--cache", io::RunLock::Claim::kFile);
  search::FileCache cache(cache_path);
  const StopWatch stop_watch([&](int sig) {
    cache.seal();
    std::fprintf(stderr,
                 "\nfgscaffold: %s stopped by %s: every completed evaluation is in the journal %s "
                 "(the evaluations in flight are dropped); resume with the same command%s: %s\n",
                 common.subcommand.c_str(), signal_name(sig), cache.path().string().c_str(),
                 farm ? ", under the same MPI launch" : "", common.resume_command.c_str());
  });
  const std::size_t foreign = cache.count_keys(
      [&study](const std::string& key) { return study::is_foreign_cache_key(study, key); });
  if (foreign > 0)
    progress(common,
             common.subcommand + " cache " + cache_path.string() + ": " + std::to_string(foreign) +
                 " records of another model version are ignored (this is model version " +
                 study.model_version + ")",
             true);
  if (cache.loaded() > foreign)
    progress(common,
             common.subcommand + " resuming: " + std::to_string(cache.loaded() - foreign) +
                 " cached evaluations in " + cache_path.string(),
             true);

  // The search with the coupled evaluator (closure + defect lattice + day loop per candidate),
  // each evaluation counted for the progress bar. Its total is the search budget plus the reference
  // designs (an upper bound: the search may stop early and cache hits take no time); evaluations at
  // the final fidelity are counted on a line of their own, without an ETA.
  study::RunOptions o;
  o.pareto = pareto;
  o.threads = common.threads;
  if (farm) {
    // Every evaluation goes to the farm; enough threads here that the farm's slots, not this rank's
    // threads, bound the search's concurrent requests (the result depends on neither).
    const int own = common.threads > 0 ? common.threads : omp_get_max_threads();
    o.threads = std::max(own, farm->slots());
    progress(common,
             common.subcommand + " MPI: " + std::to_string(farm->workers()) + " worker ranks, " +
                 std::to_string(farm->slots()) + " evaluation slots, up to " +
                 std::to_string(o.threads) + " concurrent requests",
             true);
  }
  const study::DesignEvaluator coupled = study::coupled_evaluator(study.defect);
  const std::string prefix = common.subcommand + " " + study.name;
  const long budget =
      !pareto ? long(study.search.max_evaluations)
      : study.front_method == study::FrontMethod::kBayes
          ? long(study.bayes.max_evaluations)
          : search::initial_sample_count(study.pareto, study.variables.size()) +
                4L * study.pareto.anchor_search.max_evaluations +
                long(study.pareto.subproblems) * study.pareto.sweep_search.max_evaluations;
  Progress bar(common, prefix,
               double((budget + long(study.references.size())) * long(study.fidelity.seeds.size())),
               "evaluations", true);
  std::mutex final_mutex;
  std::optional<Progress> final_bar;
  auto count = [&](bool at_search_fidelity) {
    if (at_search_fidelity) {
      bar.advance(1, !pareto);  // pareto: the run's line after each evaluation shows the count
    } else {
      std::lock_guard<std::mutex> lock(final_mutex);
      if (!final_bar) final_bar.emplace(common, prefix + " at the final fidelity", 0.0, "evaluations");
      final_bar->advance(1, true);
    }
  };
  const evaluate::Fidelity at_search = study.fidelity.fidelity;
  const study::DesignEvaluator evaluator = [&](const porosity::ClosureResult& c, const evaluate::Fidelity& f) {
    evaluate::Evaluation e = coupled(c, f);
    count(f.horizon_days == at_search.horizon_days && f.fe_element_mm == at_search.fe_element_mm);
    return e;
  };
  if (farm) {
    const study::RemoteEvaluateFn remote = farm->remote();
    o.remote = [remote, &count](const study::EvaluationRequest& r) {
      search::Outcome out = remote(r);
      count(r.fidelity == 0);
      return out;
    };
  }
  o.progress = [&](const std::string& line, bool final) {
    if (final) bar.message(common.subcommand + " " + line);
    else bar.note(line);
  };
  const study::StudyResult r = study::run_study(study, evaluator, cache, o);
  if (farm) farm->stop();  // the workers are done; the run folder is rank 0's alone
  bar.finish();
  if (final_bar) final_bar->finish();

  // The run folder, with its report.
  io::StudyRunFolder folder{out_dir, cache_path, common.subcommand, common.threads};
  folder.before_commit = [](const std::filesystem::path& staged) {
    if (const std::string e = io::write_report_or_error(staged); !e.empty())
      std::fprintf(stderr, "warning: %s\n", e.c_str());
  };
  io::write_study_run(study, r, folder);
  progress(common,
           common.subcommand + " done: " + std::to_string(r.front.size()) +
               (pareto ? " non-dominated designs" : " best design") + ", " +
               std::to_string(r.evaluations) + " evaluations (" + std::to_string(r.cache_hits) +
               " cached), " + core::to_string(r.status) + " -> " + out_dir.string(),
           true);
  return r.status == core::SolveStatus::kInfeasible ? 1 : 0;
}

/// The study on an MPI farm: rank 0 runs it, the other ranks evaluate its requests; one rank alone
/// runs it as without MPI.
int run_on_farm(const CommonOptions& common, bool pareto, const std::string& cache_option,
                bool no_final, const study::MpiLaunch& launch) {
  study::MpiSession session;
  if (launch.size > 1 && session.size() != launch.size)
    // E.g. srun without its MPI plugin, or mpirun of another MPI: each rank would run alone.
    throw core::InputError("", "", "",
                           "started as " + std::to_string(launch.size) + " tasks (" +
                               launch.variable + ") but MPI's world has " +
                               std::to_string(session.size()) +
                               (session.size() == 1 ? " rank" : " ranks") +
                               ": launch with the MPI fgscaffold was built with (srun "
                               "--mpi=pmix or pmi2, or its mpirun)");
  if (session.size() == 1)
    return run_here(common, load_checked_study(common, no_final), pareto, cache_option, nullptr);

  // Every rank loads the study; an error here must still reach the handshake (or the other ranks
  // would wait for this one).
  std::optional<study::Study> study;
  std::optional<study::ResolvedObjectives> resolved;
  std::string fingerprint;
  std::exception_ptr error;
  try {
    study.emplace(load_checked_study(common, no_final));
    resolved.emplace(study::resolve_objectives(*study));
    fingerprint = study::study_fingerprint(*study);
  } catch (...) {
    error = std::current_exception();
    study.reset();
  }

  if (session.rank() != 0) {
    // A worker owns no file: on a signal it drops its evaluations in flight and ends, which ends the
    // job. It first leaves rank 0 a grace period: when the whole job was signalled (mpirun passes a
    // scheduler's SIGTERM to every rank), rank 0 seals the journal within its 50 ms poll and exits,
    // and mpirun then ends this rank; a worker that ended at once could get rank 0 killed first.
    core::quiet_stop_note();
    const StopWatch stop_watch([&](int sig) {
      std::fprintf(stderr, "\nfgscaffold: %s worker rank %d stopped by %s (its evaluations in flight are dropped; "
                           "rank 0 keeps the journal)\n",
                   common.subcommand.c_str(), session.rank(), signal_name(sig));
      std::fflush(stderr);
      std::this_thread::sleep_for(std::chrono::seconds(2));
    });
    study::wire::Hello hello;
    hello.ok = study.has_value();
    hello.slots = common.threads > 0 ? common.threads : omp_get_max_threads();
    hello.text = fingerprint;
    if (error) try {
        std::rethrow_exception(error);
      } catch (const std::exception& e) {
        hello.text = e.what();
      } catch (...) {
        hello.text = "unknown error";
      }
    if (!study) {
      study::serve_farm(session, hello, {});
    } else {
      const study::DesignEvaluator evaluator = study::coupled_evaluator(study->defect);
      study::serve_farm(session, hello, [&](const study::EvaluationRequest& request) {
        return study::serve_request(*study, *resolved, evaluator, request);
      });
    }
    return 0;  // the job's exit status and any error message are rank 0's
  }

  // Throws rank 0's or a worker's error; stops the workers when run_here throws.
  study::FarmMaster farm(session, fingerprint, error);
  return run_here(common, *study, pareto, cache_option, &farm);
}
}  // namespace

/// Shared by `search` and `pareto`: run the study named by common.input with the coupled evaluator,
/// in this process or, under MPI, on a farm of ranks.
void add_study_options(CLI::App& app, StudyCommandOptions& opt, const std::string& no_final_help) {
  app.add_option("--cache", opt.cache, "evaluation cache file (default <out>.cache)");
  app.add_flag("--no-final", opt.no_final, no_final_help);
  app.add_flag("--mpi", opt.mpi, kMpiFlagHelp);
}

int run_study_command(const CommonOptions& common, bool pareto, const StudyCommandOptions& opt) {
  const std::string& cache_option = opt.cache;
  const bool no_final = opt.no_final, mpi = opt.mpi;
  const study::MpiLaunch launch = study::detect_mpi_launch();
  if (!study::mpi_available()) {
    if (mpi) throw core::InputError("", "--mpi", "", "this build has no MPI");
    if (launch.size > 1 || launch.rank > 0)
      throw core::InputError("", "", "",
                             "started by an MPI launcher (" + launch.variable +
                                 ") but this build has no MPI: each rank would run the study");
  } else if (mpi || launch.launched) {
    return run_on_farm(common, pareto, cache_option, no_final, launch);
  }
  return run_here(common, load_checked_study(common, no_final), pareto, cache_option, nullptr);
}

namespace {
const bool registered = register_command({
    "search",
    "single-objective design search of a study (first objective, under its constraints)",
    [](CLI::App& app) -> Runner {
      auto opt = std::make_shared<StudyCommandOptions>();
      add_study_options(app, *opt, "skip the re-evaluation at the final fidelity");
      return [opt](const CommonOptions& common) { return run_study_command(common, false, *opt); };
    },
});
}  // namespace

}  // namespace fgs::cli
