#include <algorithm>
#include <map>

#include "objectives/objective.hpp"

namespace fgs::objectives {

namespace {
std::map<std::string, Objective>& registry() {
  static std::map<std::string, Objective> objectives;
  return objectives;
}
}  // namespace

const char* to_string(Sense sense) { return sense == Sense::kMaximise ? "maximise" : "minimise"; }

bool register_objective(Objective objective) {
  std::string name = objective.name;
  registry().emplace(std::move(name), std::move(objective));
  return true;
}

const Objective* find_objective(const std::string& name) {
  auto it = registry().find(name);
  return it == registry().end() ? nullptr : &it->second;
}

std::vector<std::string> objective_names() {
  std::vector<std::string> names;
  for (const auto& [name, objective] : registry()) names.push_back(name);
  return names;
}

double as_minimised(const Objective& objective, double value) {
  return objective.sense == Sense::kMaximise ? -value : value;
}

}  // namespace fgs::objectives
