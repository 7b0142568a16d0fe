// 99.9th volume percentile of the scaffold's von Mises stress at day 0.
#include "objectives/objective.hpp"

namespace fgs::objectives {
namespace {
const bool registered = register_objective({
    "p999_von_mises", "MPa", Sense::kMinimise,
    "99.9th volume percentile of scaffold von Mises stress at day 0",
    [](const evaluate::Evaluation& e) { return e.p999_von_mises_MPa; },
});
}  // namespace
}  // namespace fgs::objectives
