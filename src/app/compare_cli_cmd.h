#pragma once
// `relight compare`'s registration (its options and help; the comparison: app/compare_cmd.h).
// Its errors exit 2: it reserves 1 for "the images differ".
#include "app/common.h"

namespace relight {

Command add_compare_command(CLI::App& app, const GlobalOptions& global);

}  // namespace relight
