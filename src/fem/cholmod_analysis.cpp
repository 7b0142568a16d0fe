#include "fem/cholmod_analysis.hpp"

namespace fgs::fem {

std::mutex& cholmod_analysis_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace fgs::fem
