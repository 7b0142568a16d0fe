#pragma once
/// Fault injection for the reliability tests: a kill or a full disk at a named point of a run, made
/// deterministic. Inactive unless the environment variable FGS_FAULT is set:
///
///   FGS_FAULT=<point>[@<n>][:kill|:enospc]
///
/// makes the n-th pass (default 1) through fault point <point> end the process with SIGKILL (kill,
/// the default) or report "No space left on device" to the writer at that point (enospc). Points:
/// checkpoint.saved (evaluate, after a checkpoint is on disk), file.partial (write_file_atomic, half
/// of the bytes written), run.write (every file a run folder writes), run.staged (commit, every file
/// staged), run.swapped (commit, the new folder in place, the old one not yet removed), journal.torn
/// (a study journal record half written), journal.stored (a study journal record written whole).
namespace fgs::core {

/// Pass through `point`: kills the process if FGS_FAULT says so; returns true if the caller must
/// fail as if the disk were full.
bool fault_point(const char* point);
/// True if FGS_FAULT names `point` (for writers that must split a write to reach it).
bool fault_armed(const char* point);

}  // namespace fgs::core
