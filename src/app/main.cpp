// relight: one binary, one subcommand per use. Each subcommand reads as its pipeline; each is
// registered by its own file (add_<name>_command in app/*_cmd.h: its options, help texts and
// defaults), and main() runs the one given.
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <new>
#include <regex>
#include <string>
#include <vector>

#include "app/bench.h"
#include "app/common.h"
#include "app/compare_cli_cmd.h"
#include "app/info_cmd.h"
#include "app/precompute_cmd.h"
#include "app/reference_cmd.h"
#include "app/render_cmd.h"
#include "app/samples_cmd.h"
#include "app/view_cmd.h"
#include "core/fileio.h"

using namespace relight;

namespace {

// CLI11's messages, where one reads as an internal detail, in the words of the rest: an option
// given twice ("--paths: At Most 1 required but received 2") is refused, not taken last-wins.
std::string plain_parse_error(const std::string& what) {
  static const std::regex twice(R"(^(.*): At Most 1 required but received ([0-9]+)$)");
  std::smatch m;
  if (std::regex_match(what, m, twice)) return m[1].str() + ": given " + m[2].str() + " times (give it once)";
  return what;
}

// Parses the command line and runs the subcommand given: its exit status. Parse errors exit 2;
// a subcommand's errors are one line each and exit its error status.
int run(CLI::App& app, const std::vector<Command>& commands, const GlobalOptions& global, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error.
    std::fprintf(stderr, "relight: error: %s (see relight --help)\n", plain_parse_error(e.what()).c_str());
    return 2;
  }
  const Command* given = nullptr;
  for (const Command& c : commands)
    if (*c.app) given = &c;
  if (!given) return 1;
  try {
    std::unique_ptr<tbb::global_control> limit;
    if (global.threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, global.threads);
    return given->run();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "relight: error: out of memory: relight %s needs more memory than this machine has (film size, "
                         "sample or coefficient counts, or the scene's size)\n",
                 app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name().c_str());
    return given->error_status;
  } catch (const std::exception& e) {
    // (compare reserves 1 for "images differ"; its errors exit 2.)
    std::fprintf(stderr, "relight: error: %s\n", e.what());
    return given->error_status;
  }
}

}  // namespace

int main(int argc, char** argv) {
  remove_temporaries_on_signals();
  CLI::App app{"relight: fixed-view cinematic relighting with multi-bounce global illumination"};
  app.require_subcommand(1);
  app.fallthrough();  // the global options (-q, --threads) may follow the subcommand too
  GlobalOptions global;
  app.add_option("--threads", global.threads, "Worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", global.quiet, "No progress bar");

  // The subcommands, in the order --help lists them.
  std::vector<Command> commands;
  for (auto add : {add_reference_command, add_samples_command, add_precompute_command, add_merge_command,
                   add_info_command, add_devices_command, add_render_command, add_view_command, add_compare_command,
                   add_bench_command})
    commands.push_back(add(app, global));
  return run(app, commands, global, argc, argv);
}
