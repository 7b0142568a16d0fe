#pragma once
/// Named objectives and constraints over an evaluation. Each lives in its own file of this folder and
/// registers itself at static initialisation, so a study file can name it and adding one is adding a
/// file (see ingrowth_horizon.cpp for the pattern).
#include <functional>
#include <string>
#include <vector>

#include "evaluate/evaluation.hpp"

namespace fgs::objectives {

enum class Sense { kMinimise, kMaximise };
/// "minimise" or "maximise".
const char* to_string(Sense sense);

struct Objective {
  std::string name;         ///< as written in study files, snake_case
  std::string unit;         ///< unit of the value, e.g. "MPa", "%", "% day"
  Sense sense = Sense::kMinimise;  ///< direction when used as an objective
  std::string description;  ///< one line: what is computed
  /// The value for one feasible evaluation; NaN when the evaluation lacks the data it needs.
  std::function<double(const evaluate::Evaluation&)> compute;
};

/// Add an objective to the registry (a later registration of the same name is ignored); returns true
/// so it can initialise a static.
bool register_objective(Objective objective);
/// The objective called `name`, or null.
const Objective* find_objective(const std::string& name);
/// Every registered name, sorted.
std::vector<std::string> objective_names();

/// The value in "smaller is better" form: value for kMinimise, -value for kMaximise.
double as_minimised(const Objective& objective, double value);

}  // namespace fgs::objectives
