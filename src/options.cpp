#include "kickgas/options.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace po = boost::program_options;

namespace kickgas {

std::vector<double> parse_list(const std::string& option, const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
    if (used == 0 || used != item.size() || !std::isfinite(v))
      throw UsageError("--" + option + " " + text + ": '" + item + "' is not a number; expected a comma-separated list of numbers");
    out.push_back(v);
  }
  if (out.empty()) throw UsageError("--" + option + ": empty list");
  return out;
}

void require_writable_parent(const std::string& option, const std::string& path) {
  if (path.empty()) return;
  const std::filesystem::path p(path);
  const auto dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw UsageError("--" + option + " " + path + ": directory '" + dir.string() + "' does not exist");
}

bool read_options(int argc, const char* const* argv, const po::options_description& opts, const std::string& command,
                  const std::string& help_footer, po::variables_map& vm) {
  try {
    po::store(po::parse_command_line(argc, argv, opts), vm);
    if (vm.count("help")) {
      std::cout << "usage: kickgas " << command << " [options]\n\n" << opts << "\n" << help_footer;
      return false;
    }
    if (vm.count("config")) {
      const auto path = vm["config"].as<std::string>();
      std::ifstream in(path);
      if (!in) throw UsageError("--config " + path + ": cannot open the file for reading");
      po::store(po::parse_config_file(in, opts), vm);
    }
    po::notify(vm);
  } catch (const po::error& e) {
    throw UsageError(std::string(e.what()) + " (see kickgas " + command + " --help)");
  }
  return true;
}

std::map<std::string, std::string> options_as_text(const po::variables_map& vm) {
  std::map<std::string, std::string> out;
  for (const auto& [key, value] : vm) {
    std::ostringstream s;
    const auto& any = value.value();
    if (auto* v = boost::any_cast<std::string>(&any)) s << *v;
    else if (auto* i = boost::any_cast<int>(&any)) s << *i;
    else if (auto* d = boost::any_cast<double>(&any)) s.precision(17), s << *d;
    else if (auto* u = boost::any_cast<std::uint64_t>(&any)) s << *u;
    else if (auto* b = boost::any_cast<bool>(&any)) s << (*b ? "true" : "false");
    out[key] = s.str();
  }
  return out;
}

}  // namespace kickgas
