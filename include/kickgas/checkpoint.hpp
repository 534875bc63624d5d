#pragma once
// Checkpoint files: one per (point, replica) task, in RESULT.h5.ckpt/, each written to a
// temporary file and renamed, so a kill at any moment leaves either the old or the new one.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "kickgas/config.hpp"

namespace kickgas {

// A fingerprint of everything that determines the numbers (not output paths, progress or
// checkpoint settings): resuming under a different configuration is refused.
std::uint64_t config_fingerprint(const RunConfig& cfg);

std::string checkpoint_dir(const std::string& output);
std::string checkpoint_path(const std::string& output, int point, int replica);

// Writes payload atomically with a header (magic, fingerprint).
void write_checkpoint(const std::string& path, std::uint64_t fingerprint, const std::vector<char>& payload);
// The payload, or nothing when there is no checkpoint. Throws UsageError for a checkpoint of
// another configuration, std::runtime_error for a corrupt file.
std::optional<std::vector<char>> read_checkpoint(const std::string& path, std::uint64_t fingerprint);

}  // namespace kickgas
