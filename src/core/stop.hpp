#pragma once
/// A process-wide request to stop at the next clean point (the CLI's SIGINT / SIGTERM handler sets
/// it; long loops poll it through a should_stop callback and throw core::Interrupted).
namespace fgs::core {

/// Install the handlers: the first SIGINT or SIGTERM records a stop request and prints one line; a
/// second one ends the process at once (the default action of that signal).
void install_stop_handlers();
/// Leave out that line (the ranks of an MPI farm other than rank 0, whose own line says what happens).
void quiet_stop_note();
/// The signal that asked to stop (SIGINT, SIGTERM), or 0 if none.
int stop_signal();
/// True once a stop was requested.
inline bool stop_requested() { return stop_signal() != 0; }
/// Record a stop request as if `signal` had arrived (tests, embedding callers).
void request_stop(int signal);
/// Forget a stop request (tests).
void clear_stop();

}  // namespace fgs::core
