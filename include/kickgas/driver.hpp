#pragma once
// The MPI replica-ensemble driver: the only part of kickgas that knows about MPI.
namespace kickgas {

// `kickgas run ...`: returns the process exit status (0 done, 2 bad input, 3 a replica stopped
// with an error such as inelastic collapse, 4 I/O error).
int run_command(int argc, const char* const* argv);

}  // namespace kickgas
