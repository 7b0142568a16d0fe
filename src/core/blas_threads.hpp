#pragma once
/// The BLAS under CHOLMOD's supernodal factorisations runs on one thread.
///
/// Debian's OpenBLAS (openblas-pthread) starts one worker per core, and after every call its workers
/// spin in sched_yield for a while. On a 2-core machine they take CPU time from the OpenMP loops
/// beside them (a poroelastic update took 10-16 % longer), and the BLAS summation order would
/// depend on the machine's core count. The factors here are small enough that one thread loses
/// nothing.

namespace fgs::core {

/// Sets the OpenBLAS thread count to 1 if the BLAS linked at run time is OpenBLAS (looked up by
/// name, so any other BLAS is left as it is); the caller's OpenMP thread count is kept. The setting
/// is process-wide and permanent. Idempotent and thread-safe; call before a factorisation.
void use_single_threaded_blas();

}  // namespace fgs::core
