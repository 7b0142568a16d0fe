#include "core/error.hpp"

namespace fgs::core {

namespace {
std::string compose(const std::string& file, const std::string& key, const std::string& value,
                    const std::string& rule) {
  std::string msg = file.empty() ? std::string("command line") : file;
  if (!key.empty()) msg += (file.empty() ? ": option '" : ": key '") + key + "'";
  if (!value.empty()) msg += " = " + value;
  msg += ": " + rule;
  return msg;
}
}  // namespace

InputError::InputError(std::string file, std::string key, std::string value, std::string rule)
    : std::runtime_error(compose(file, key, value, rule)),
      file_(std::move(file)),
      key_(std::move(key)),
      value_(std::move(value)),
      rule_(std::move(rule)) {}

const char* to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kNotConverged: return "not_converged";
    case SolveStatus::kInfeasible: return "infeasible";
  }
  return "unknown";
}

}  // namespace fgs::core
