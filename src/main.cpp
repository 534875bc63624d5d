// kickgas: event-driven MD of randomly driven inelastic hard disks, run as an MPI replica ensemble.
#include <mpi.h>

#include <cstring>
#include <iostream>

#include "kickgas/driver.hpp"

namespace {
void usage() {
  std::cout << "usage: kickgas run [options]          simulate; kickgas run --help lists the options\n";
}
}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int status = 0;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage();
    status = argc < 2 ? 2 : 0;
  } else if (std::strcmp(argv[1], "run") == 0) {
    status = kickgas::run_command(argc - 1, argv + 1);
  } else {
    std::cerr << "kickgas: unknown command '" << argv[1] << "'\n";
    usage();
    status = 2;
  }
  MPI_Finalize();
  return status;
}
