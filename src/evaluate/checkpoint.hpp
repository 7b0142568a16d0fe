#pragma once
/// Checkpoint files of a regeneration run: a binary image of RegenerationState tagged with a
/// key (a hash of everything the run depends on), so a checkpoint is only resumed by the same run.
#include <optional>
#include <string>

#include "evaluate/regeneration.hpp"

namespace fgs::evaluate {

/// 64-bit FNV-1a hash of `text`, as 16 hex digits (stable across machines and builds).
std::string stable_hash(const std::string& text);

/// The bytes of a checkpoint of `state` for the run identified by `key`.
std::string encode_checkpoint(const RegenerationState& state, const std::string& key);

/// The state in `bytes`, or nothing if they belong to another run (different key) or are truncated or
/// corrupt (an interrupted write): the caller then starts afresh.
std::optional<RegenerationState> decode_checkpoint(const std::string& bytes, const std::string& key);

}  // namespace fgs::evaluate
