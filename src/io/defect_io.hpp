#pragma once
/// Defect files (TOML, schema_version = 1) in, resolved defect specs out as JSON (for manifests).
/// Parsed strictly: an unknown key, a wrong type, a value out of range or an inconsistent combination
/// throws core::InputError naming the file, the key, the value and the rule.
#include <string>

#include <nlohmann/json.hpp>

#include "defect/defect_spec.hpp"

namespace fgs::io {

/// Read and validate a defect file.
defect::DefectSpec load_defect(const std::string& path);
/// The same from text; `name` stands for the file in messages.
defect::DefectSpec parse_defect(const std::string& text, const std::string& name);
/// Every field of a spec, in the file's layout and units (permeability in m^4/(N s) as in the file).
nlohmann::json defect_to_json(const defect::DefectSpec& spec);

}  // namespace fgs::io
