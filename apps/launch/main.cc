// hpt_launch [--host NAME] DEPLOYMENT.yaml: starts the processes of a deployment file (those of
// host NAME when the file names hosts) and watches them.
//
//   hpt_launch config/deploy/teach_demo.yaml                      (one host)
//   hpt_launch --host server config/two_pc/teach.yaml             (on the robot-side PC)
//   hpt_launch --host client config/two_pc/teach.yaml             (on the vision-side PC)
//
// Exit codes: 0 every `wait` process succeeded, 1 a process failed, 2 bad command line,
// deployment file or missing program, 130 stopped by a signal.
#include <cstdio>

#include "hpt/cli/command_line.h"
#include "launcher.h"

int main(int argc, char** argv) {
  hpt::cli::App app{"Start, watch and stop a described set of HumanPT processes"};
  std::string file;
  std::string bin_dir;
  std::string host;
  app.add_option("deployment", file, "deployment file (YAML)")->required();
  app.add_option("--bin-dir", bin_dir, "folder of the hpt_* apps (default: this program's folder)");
  app.add_option("--host", host,
                 "run only this host's processes (required when the file lists hosts); each HumanPT app "
                 "gets --participant <the host's participant file>");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (bin_dir.empty()) bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path().string();

  auto d = hpt::LoadConfig<hpt::apps::Deployment>(file);
  if (!d) {
    std::fprintf(stderr, "hpt_launch: %s\n", d.error().ToString().c_str());
    return 2;
  }
  auto part = hpt::apps::SelectHost(*d, host);
  if (!part) {
    std::fprintf(stderr, "hpt_launch: %s: %s\n", file.c_str(), part.error().ToString().c_str());
    return 2;
  }
  if (auto s = hpt::apps::CheckApps(*part, bin_dir); !s) {
    std::fprintf(stderr, "hpt_launch: %s: %s\n", file.c_str(), s.error().ToString().c_str());
    return 2;
  }
  return hpt::apps::RunDeployment(*part, bin_dir);
}
