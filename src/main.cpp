// kickgas: event-driven MD of randomly driven inelastic hard disks, run as an MPI replica ensemble.
#include <mpi.h>

#include <cstring>
#include <iostream>

#include "kickgas/commands.hpp"
#include "kickgas/driver.hpp"
#include "kickgas/pair_command.hpp"

namespace {
void usage(std::ostream& out) {
  out << "usage: kickgas run [options]              simulate (kickgas run --help lists the options)\n"
         "       kickgas pair [options]             the two-particle scene (kickgas pair --help)\n"
         "       kickgas summary RESULT.h5 [--json]  print the summary of a result file\n"
         "       kickgas merge -o OUT.h5 IN.h5 ...   combine the results of separate jobs\n"
         "       kickgas plan PILOT.h5 --target-stderr NAME=REL,...  core-hours a target run needs\n"
         "       kickgas theory --phi PHI [--dimension D] [--alpha A,...]  kinetic-theory curves as JSON\n";
}
}  // namespace

int main(int argc, char** argv) {
  // `kickgas theory` needs no MPI, and the analysis calls it often: it skips MPI_Init (about 1 s).
  if (argc >= 2 && std::strcmp(argv[1], "theory") == 0) return kickgas::theory_command(argc - 1, argv + 1);
  MPI_Init(&argc, &argv);
  int status = 0;
  const char* command = argc >= 2 ? argv[1] : "";
  if (argc < 2) {
    usage(std::cerr);
    status = 2;
  } else if (std::strcmp(command, "--help") == 0 || std::strcmp(command, "-h") == 0) {
    usage(std::cout);
  } else if (std::strcmp(command, "run") == 0) {
    status = kickgas::run_command(argc - 1, argv + 1);
  } else if (std::strcmp(command, "pair") == 0) {
    status = kickgas::pair_command(argc - 1, argv + 1);
  } else if (std::strcmp(command, "summary") == 0) {
    status = kickgas::summary_command(argc - 1, argv + 1);
  } else if (std::strcmp(command, "merge") == 0) {
    status = kickgas::merge_command(argc - 1, argv + 1);
  } else if (std::strcmp(command, "plan") == 0) {
    status = kickgas::plan_command(argc - 1, argv + 1);
  } else {
    std::cerr << "kickgas: unknown command '" << command << "'\n";
    usage(std::cerr);
    status = 2;
  }
  MPI_Finalize();
  return status;
}
