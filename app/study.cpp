#include "study.hpp"

#include <filesystem>

namespace cager::cli {

void add_coords_options(CLI::App& cmd, std::string& coords, int& hc_resolution, const std::string& coords_help) {
  cmd.add_option("--coords", coords, coords_help)->capture_default_str();
  cmd.add_option("--hc-resolution", hc_resolution, "Harmonic coordinates grid resolution")->capture_default_str();
}

void add_coords_options(CLI::App& cmd, std::vector<std::string>& coords, int& hc_resolution,
                        const std::string& coords_help) {
  cmd.add_option("--coords", coords, coords_help)->delimiter(',')->capture_default_str();
  cmd.add_option("--hc-resolution", hc_resolution, "Harmonic coordinates grid resolution")->capture_default_str();
}

std::string dataset_name(const std::string& mesh) {
  std::string dataset = std::filesystem::path(mesh).parent_path().filename().string();
  if (dataset.empty()) dataset = std::filesystem::path(mesh).stem().string();
  return dataset;
}

void write_study(const std::string& out, const std::string& name, const nlohmann::json& data, const std::string& md,
                 const GlobalOptions& global, const std::string& lead) {
  write_json(out + "/" + name + ".json", data);
  write_text(out + "/" + name + ".md", md);
  say(global, lead + md);
}

}  // namespace cager::cli
