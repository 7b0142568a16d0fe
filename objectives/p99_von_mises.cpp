// 99th volume percentile of the scaffold's von Mises stress at day 0: a peak measure that does not
// hinge on single stair-step voxels.
#include "objectives/objective.hpp"

namespace fgs::objectives {
namespace {
const bool registered = register_objective({
    "p99_von_mises", "MPa", Sense::kMinimise,
    "99th volume percentile of scaffold von Mises stress at day 0",
    [](const evaluate::Evaluation& e) { return e.p99_von_mises_MPa; },
});
}  // namespace
}  // namespace fgs::objectives
