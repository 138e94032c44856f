#pragma once
// `relight compare`: two EXRs, or two folders of EXR sequences with an HTML report.
// Exit status: 0 pass, 1 fail, 2 error (unreadable or corrupted image, size or channel mismatch).
// With none of --fail, --failpercent, --failrelative given it fails, as idiff does, on any value
// that differs by more than kCompareDefaultFail: a gate that forgets its tolerance fails loudly.
#include <string>

#include "core/display.h"

namespace relight {

// The largest absolute difference of any compared value that passes when no tolerance is given.
inline constexpr double kCompareDefaultFail = 1e-6;

struct CompareArgs {
  std::string test, reference;   // files, or folders
  std::string channels = "beauty";
  double fail_abs = -1;          // pixel threshold for failing (with fail_percent)
  double fail_relative = -1;     // fail if relRMSE exceeds this
  double fail_percent = -1;      // fail if more than this % of pixels exceed the pixel threshold
  double threshold = 0.01;       // pixel threshold when --fail is not given
  std::string diff;              // file mode: diff EXR (+ amplified PNG beside it)
  double amplify = 16;           // gain of the diff PNG
  bool amplify_given = false;    // (refused where no diff PNG is written)
  bool json = false;
  std::string report;            // folder mode: report folder (default: compare_report)
  DisplayOptions display;        // reference and test PNGs in the report
};

// Throws Error for errors (the caller exits 2); returns 0 pass, 1 fail.
int cmd_compare(const CompareArgs& args);

}  // namespace relight
