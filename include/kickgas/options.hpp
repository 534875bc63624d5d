#pragma once
// Option handling shared by the commands that read a configuration (kickgas run, kickgas pair):
// the command line and an INI file with the same keys (the command line wins), lists of numbers,
// and range checks whose message names the option, the value and the allowed range.
#include <boost/program_options.hpp>

#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace kickgas {

// Bad input: the command prints the message and exits with status 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "0.1,0.5,0.9" -> {0.1, 0.5, 0.9}; anything but finite numbers is a UsageError naming --option.
std::vector<double> parse_list(const std::string& option, const std::string& text);

template <class T>
void require(const std::string& option, T value, bool ok, const std::string& allowed) {
  if (!ok) {
    std::ostringstream msg;
    msg << "--" << option << " " << value << ": out of range; allowed " << allowed;
    throw UsageError(msg.str());
  }
}

// The directory an output path names must exist.
void require_writable_parent(const std::string& option, const std::string& path);

// Parses the command line, then the INI file of --config (if given), into vm. Returns false after
// printing "usage: kickgas COMMAND [options]", the options and help_footer when --help was asked.
bool read_options(int argc, const char* const* argv, const boost::program_options::options_description& opts,
                  const std::string& command, const std::string& help_footer,
                  boost::program_options::variables_map& vm);

// Every option's value as text (after defaults), for a result file's parameters group.
std::map<std::string, std::string> options_as_text(const boost::program_options::variables_map& vm);

}  // namespace kickgas
