#include "kickgas/checkpoint.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace kickgas {

namespace {

constexpr std::uint64_t kMagic = 0x6b69636b67617331ull;  // "kickgas1"

// FNV-1a, 64 bit: stable across runs and machines (std::hash is not).
std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 0xcbf29ce484222325ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace

std::uint64_t config_fingerprint(const RunConfig& cfg) {
  // target-stderr and max-walltime decide how many replicas run, never what a replica computes.
  static const char* const ignored[] = {"output", "summary-json", "resume", "checkpoint-interval", "overwrite",
                                        "target-stderr", "max-walltime",
                                        "progress-interval", "quiet", "config", "help"};
  std::uint64_t h = fnv1a(KICKGAS_VERSION);
  for (const auto& [key, value] : cfg.as_text) {
    bool skip = false;
    for (const char* k : ignored) skip = skip || key == k;
    if (!skip) h = fnv1a(key + "=" + value + ";", h);
  }
  return h;
}

std::string checkpoint_dir(const std::string& output) { return output + ".ckpt"; }

std::string checkpoint_path(const std::string& output, int point, int replica) {
  char name[64];
  std::snprintf(name, sizeof name, "/task_p%04d_r%06d.bin", point, replica);
  return checkpoint_dir(output) + name;
}

void write_checkpoint(const std::string& path, std::uint64_t fingerprint, const std::vector<char>& payload) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write checkpoint " + tmp);
    const std::uint64_t size = payload.size();
    out.write(reinterpret_cast<const char*>(&kMagic), sizeof kMagic);
    out.write(reinterpret_cast<const char*>(&fingerprint), sizeof fingerprint);
    out.write(reinterpret_cast<const char*>(&size), sizeof size);
    out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
    out.flush();
    if (!out) throw std::runtime_error("error writing checkpoint " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

std::optional<std::vector<char>> read_checkpoint(const std::string& path, std::uint64_t fingerprint) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::uint64_t magic = 0, fp = 0, size = 0;
  in.read(reinterpret_cast<char*>(&magic), sizeof magic);
  in.read(reinterpret_cast<char*>(&fp), sizeof fp);
  in.read(reinterpret_cast<char*>(&size), sizeof size);
  if (!in || magic != kMagic) throw std::runtime_error("corrupt checkpoint " + path);
  if (fp != fingerprint)
    throw UsageError("--resume: checkpoint " + path +
                     " belongs to a different configuration or kickgas version (this is " KICKGAS_VERSION
                     "; only output paths, progress and checkpoint settings may change between a run "
                     "and its resumption)");
  std::vector<char> payload(size);
  in.read(payload.data(), static_cast<std::streamsize>(size));
  if (!in) throw std::runtime_error("truncated checkpoint " + path);
  return payload;
}

}  // namespace kickgas
