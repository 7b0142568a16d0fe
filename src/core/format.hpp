#pragma once
/// Number text for messages.
#include <string>

namespace fgs::core {

/// Shortest text that reads back as exactly `value` ("0.1", "1e-08", "inf"): the one number format of
/// every error message, so a message shows the value the program actually saw.
std::string format_number(double value);

}  // namespace fgs::core
