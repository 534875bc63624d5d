#pragma once
// `kickgas summary` and `kickgas merge`: commands on result files. Both run on one process
// (merge writes through MPI_COMM_SELF), after main's MPI_Init.
//
// argv[0] is the command's name ("summary", "merge"), as for run_command. Exit status: 0 done,
// 2 bad input (usage, unreadable or incompatible files, duplicated replicas; no output file is
// created), 4 error writing the output.
#include <string>
#include <vector>

namespace kickgas {

// kickgas summary RESULT.h5 [--json]: prints summary_table (or summary_json) of the file.
int summary_command(int argc, const char* const* argv);

// kickgas merge -o OUT.h5 IN.h5 ...: combines the results of separate jobs (see merge_result_files).
int merge_command(int argc, const char* const* argv);

// Reads the inputs, merges them and writes `output` atomically. Replicas of the same (alpha, phi)
// point are merged (rows sorted by replica number, series merged in that order, histograms
// summed); other points are united, in order of first appearance. Throws UsageError when the
// configurations differ in anything but the options in merge_ignored_options() and the seed, when
// one point has different seeds in two inputs, when a (point, replica, seed) is in two inputs, or
// when an input is unreadable; std::runtime_error when the output cannot be written. Returns
// warnings: different points whose replicas share random streams (correlated fluctuations).
// An existing output is refused (UsageError) unless overwrite.
std::vector<std::string> merge_result_files(const std::vector<std::string>& inputs, const std::string& output,
                                            bool overwrite = false);

// kickgas plan PILOT.h5 --target-stderr NAME=REL,... [--replicas R] [--ranks P] [--json]: the replicas
// and core-hours a target run of the pilot's configuration needs (docs/jobs.md, "Target precision").
// Exit status 0, or 2 for bad input or a pilot that does not resolve a target.
int plan_command(int argc, const char* const* argv);

// `kickgas theory --phi PHI [--dimension D] [--alpha LIST] [--points N] [--curves ...]`: the
// kinetic-theory references of the statistics (observable_info.hpp) over alpha and the theory
// densities of the histograms, as JSON on stdout (docs/theory.md, "kickgas theory"). No MPI.
int theory_command(int argc, const char* const* argv);

// The options that may differ between the inputs of a merge (besides the seed, which may differ
// between different points only).
const std::vector<std::string>& merge_ignored_options();

}  // namespace kickgas
