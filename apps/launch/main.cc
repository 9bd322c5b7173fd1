// hpt_launch DEPLOYMENT.yaml: starts the processes of a deployment file and watches them.
#include <cstdio>

#include "hpt/cli/command_line.h"
#include "launcher.h"

int main(int argc, char** argv) {
  hpt::cli::App app{"Start, watch and stop a described set of HumanPT processes"};
  std::string file;
  std::string bin_dir;
  app.add_option("deployment", file, "deployment file (YAML)")->required();
  app.add_option("--bin-dir", bin_dir, "folder of the hpt_* apps (default: this program's folder)");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (bin_dir.empty()) bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path().string();

  auto d = hpt::LoadConfig<hpt::apps::Deployment>(file);
  if (!d) {
    std::fprintf(stderr, "hpt_launch: %s\n", d.error().ToString().c_str());
    return 2;
  }
  if (auto s = hpt::apps::CheckApps(*d, bin_dir); !s) {
    std::fprintf(stderr, "hpt_launch: %s: %s\n", file.c_str(), s.error().ToString().c_str());
    return 2;
  }
  return hpt::apps::RunDeployment(*d, bin_dir);
}
