#include "core/fault.hpp"

#include <signal.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string>

namespace fgs::core {

namespace {
struct Fault {
  std::string point;
  long at = 1;
  bool kill = true;
};

// Parsed once; an unset or malformed variable disables every point.
const Fault* configured() {
  static const Fault* fault = [] () -> const Fault* {
    const char* env = std::getenv("FGS_FAULT");
    if (!env || !*env) return nullptr;
    static Fault f;
    std::string s = env;
    if (const auto colon = s.find(':'); colon != std::string::npos) {
      const std::string action = s.substr(colon + 1);
      if (action != "kill" && action != "enospc") return nullptr;
      f.kill = action == "kill";
      s.resize(colon);
    }
    if (const auto at = s.find('@'); at != std::string::npos) {
      f.at = std::strtol(s.c_str() + at + 1, nullptr, 10);
      if (f.at < 1) return nullptr;
      s.resize(at);
    }
    f.point = s;
    return &f;
  }();
  return fault;
}
std::atomic<long> g_passes{0};
}  // namespace

bool fault_armed(const char* point) {
  const Fault* f = configured();
  return f && f->point == point;
}

bool fault_point(const char* point) {
  const Fault* f = configured();
  if (!f || f->point != point) return false;
  if (g_passes.fetch_add(1) + 1 != f->at) return false;
  if (f->kill) ::raise(SIGKILL);
  return true;
}

}  // namespace fgs::core
