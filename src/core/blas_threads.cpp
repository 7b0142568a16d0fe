#include "core/blas_threads.hpp"

#include <dlfcn.h>
#include <omp.h>

#include <mutex>

namespace fgs::core {

void use_single_threaded_blas() {
  static std::once_flag once;
  std::call_once(once, [] {
    using SetThreads = void (*)(int);
    void* f = dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
    if (!f) return;
    // The OpenMP build of OpenBLAS also sets the caller's OpenMP thread count: keep ours.
    const int omp_threads = omp_get_max_threads();
    reinterpret_cast<SetThreads>(f)(1);
    omp_set_num_threads(omp_threads);
  });
}

}  // namespace fgs::core
