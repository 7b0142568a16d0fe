// Immature (woven) bone at the last simulated day: bone still maturing at the horizon.
#include <cmath>

#include "objectives/objective.hpp"

namespace fgs::objectives {
namespace {
const bool registered = register_objective({
    "immature_bone", "%", Sense::kMaximise,
    "immature bone at the horizon, % of the scaffold pore volume",
    [](const evaluate::Evaluation& e) {
      return e.immature_percent.empty() ? std::nan("") : e.immature_percent.back();
    },
});
}  // namespace
}  // namespace fgs::objectives
