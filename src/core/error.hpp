#pragma once
/// Errors at the input boundary and solver statuses shared by every module.
#include <stdexcept>
#include <string>

namespace fgs::core {

/// Bad user input: names the file, the key (dotted path), the offending value and the rule broken.
/// Thrown only at input boundaries (io, cli, options validation); `main` prints it on one line and exits 2.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string key, std::string value, std::string rule);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }
  const std::string& rule() const { return rule_; }

 private:
  std::string file_, key_, value_, rule_;
};

/// A run stopped on request (core/stop.hpp) at a clean point, its progress saved: `where` says how
/// far it got (e.g. "day 20, checkpoint written"). `main` prints it with the command that resumes.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& where);
};

/// Outcome of a solver: returned in result structs instead of throwing.
enum class SolveStatus { kConverged, kNotConverged, kInfeasible };

/// "converged", "not_converged" or "infeasible".
const char* to_string(SolveStatus status);

}  // namespace fgs::core
