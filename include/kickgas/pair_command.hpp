#pragma once
// `kickgas pair ...`: the two-particle scene (docs/pair-scene.md). Returns the exit status
// (0 done, 2 bad input naming the option, 4 I/O error).
namespace kickgas {

int pair_command(int argc, const char* const* argv);

}  // namespace kickgas
