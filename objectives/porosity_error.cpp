// Distance of the built scaffold's porosity from its target, in percentage points: the voxel-counted
// porosity when the evaluation has it, else the smooth model's value after the closure.
#include <cmath>

#include "objectives/objective.hpp"

namespace fgs::objectives {
namespace {
const bool registered = register_objective({
    "porosity_error", "%", Sense::kMinimise,
    "|porosity - target| in percentage points (voxel-counted, else smooth model)",
    [](const evaluate::Evaluation& e) {
      const double built = e.porosity_voxel > 0 ? e.porosity_voxel : e.porosity_model;
      if (!(built > 0)) return std::nan("");
      return 100.0 * std::abs(built - e.porosity_target);
    },
});
}  // namespace
}  // namespace fgs::objectives
