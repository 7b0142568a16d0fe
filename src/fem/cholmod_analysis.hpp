#pragma once
/// CHOLMOD's symbolic analyses run one at a time in the process.
///
/// On 3-D patterns CHOLMOD's default ordering tries METIS beside AMD and keeps the one with less
/// fill. That METIS keeps its random-number state in process-wide variables, so two analyses at once
/// in two threads (a study evaluating candidates side by side) interleave that state: the same
/// 13,824-unknown matrix got orderings with 1.59 M, 1.66 M and 1.68 M factor entries, and factors
/// that differ in the last bits, enough for the stochastic cell model to end elsewhere. METIS is
/// reseeded at the start of each analysis, so analyses one at a time give the same ordering on any
/// thread. Numeric factorisations and solves need no lock and still run concurrently.
///
/// Private to fem (it includes CHOLMOD's headers).

#include <Eigen/CholmodSupport>

#include <mutex>

namespace fgs::fem {

/// The lock every CHOLMOD symbolic analysis in the process holds.
std::mutex& cholmod_analysis_mutex();

/// factor.analyzePattern(matrix) under the lock.
template <class Factor, class Matrix>
void analyse_pattern(Factor& factor, const Matrix& matrix) {
  const std::lock_guard<std::mutex> lock(cholmod_analysis_mutex());
  factor.analyzePattern(matrix);
}

}  // namespace fgs::fem
