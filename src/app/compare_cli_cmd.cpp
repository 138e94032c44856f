// `relight compare`'s command line: its options, help texts and defaults (the comparison
// itself: compare_cmd.cpp).
#include "app/compare_cli_cmd.h"

#include <limits>

#include "app/compare_cmd.h"

namespace relight {

Command add_compare_command(CLI::App& app, const GlobalOptions&) {
  auto* cmp = app.add_subcommand("compare", "Compare two EXRs, or two folders of EXR sequences with an HTML report (exit 0 pass, 1 fail, 2 error; "
                                             "with no --fail, --failpercent or --failrelative, any value differing by more than 1e-6 fails, as in idiff)");
  auto ca = std::make_shared<CompareArgs>();
  cmp->add_option("test", ca->test, "Image (or folder) under test")->required();
  cmp->add_option("reference", ca->reference, "Reference image (or folder)")->required();
  cmp->add_option("--channels", ca->channels, "beauty, direct, indirect, albedo, N or channel names, comma-separated")->capture_default_str();
  cmp->add_option("--fail", ca->fail_abs, "Pixel threshold: fail if more than --failpercent of pixels (default: any) differ by more than this in some channel "
                  "(with none of --fail, --failpercent, --failrelative: any difference over 1e-6 fails)")->check(finite_in(0.0, std::numeric_limits<double>::max()));
  cmp->add_option("--failrelative", ca->fail_relative, "Fail if relRMSE exceeds this")->check(finite_in(0.0, std::numeric_limits<double>::max()));
  cmp->add_option("--failpercent", ca->fail_percent, "Percentage of pixels allowed over the pixel threshold (--fail, else --threshold)")->check(finite_in(0.0, 100.0));
  cmp->add_option("--threshold", ca->threshold, "Pixel threshold for the reported fraction of pixels over it, when --fail is not given")->check(finite_in(0.0, std::numeric_limits<double>::max()))->capture_default_str();
  cmp->add_option("--diff", ca->diff, "Files: write |test - reference| as this EXR, and an amplified PNG beside it");
  cmp->add_option("--amplify", ca->amplify, "Gain of the diff PNGs")->check(finite_in(1e-6, 1e9))->capture_default_str();
  cmp->add_option("--report", ca->report, "Folders: report folder (index.html, report.json, images/)")->capture_default_str();
  cmp->add_option("--ocio", ca->display.config, "Folders: OCIO config for the report's previews");
  cmp->add_option("--display", ca->display.display, "Folders: OCIO display");
  cmp->add_option("--view", ca->display.view, "Folders: OCIO view");
  cmp->add_flag("--json", ca->json, "Print the metrics as JSON");
  return {cmp,
          [ca, cmp] {
            ca->amplify_given = cmp->count("--amplify") > 0;
            return cmd_compare(*ca);
          },
          /*error_status=*/2};  // (1: the images differ)
}

}  // namespace relight
