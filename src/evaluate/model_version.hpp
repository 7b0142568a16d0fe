#pragma once
/// The version of the model's numbers. Evaluation caches carry it in every key, so a result computed by
/// an older model is never served for a newer one. Change it in any commit that can change an
/// evaluation's numbers for the same inputs and seed (a rule, a default, a solver tolerance, the mesh).
namespace fgs::evaluate {

inline constexpr const char* kModelVersion = "2026.12.25-3";

}  // namespace fgs::evaluate
