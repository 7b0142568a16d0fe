// Mature-bone ingrowth at the last simulated day.
#include <cmath>

#include "objectives/objective.hpp"

namespace fgs::objectives {
namespace {
const bool registered = register_objective({
    "ingrowth", "%", Sense::kMaximise,
    "mature bone at the horizon, % of the scaffold pore volume",
    [](const evaluate::Evaluation& e) {
      return e.ingrowth_percent.empty() ? std::nan("") : e.ingrowth_percent.back();
    },
});
}  // namespace
}  // namespace fgs::objectives
