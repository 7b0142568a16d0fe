// Peak von Mises stress in the scaffold at day 0 (mesh-dependent on a voxel surface; see p99).
#include "objectives/objective.hpp"

namespace fgs::objectives {
namespace {
const bool registered = register_objective({
    "peak_von_mises", "MPa", Sense::kMinimise,
    "maximum von Mises stress over scaffold elements at day 0",
    [](const evaluate::Evaluation& e) { return e.peak_von_mises_MPa; },
});
}  // namespace
}  // namespace fgs::objectives
