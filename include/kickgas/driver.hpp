#pragma once
// The MPI replica-ensemble driver: the only part of kickgas that knows about MPI.
#include <vector>

namespace kickgas {

// Every rank's bytes, concatenated in rank order, on every rank (MPI_COMM_WORLD).
std::vector<char> allgather_bytes(const std::vector<char>& mine, int ranks);

// `kickgas run ...`: returns the process exit status (0 done, every --target-stderr target
// reached; 2 bad input; 3 a replica stopped with an error such as inelastic collapse; 4 I/O error;
// 5 interrupted by a signal; 6 --max-walltime reached first, the finished replicas written).
int run_command(int argc, const char* const* argv);

}  // namespace kickgas
