#pragma once
// `relight precompute` (a scene's transfer, or a slice of its rows) and `relight merge` (the
// slices joined into one transfer file).
#include "app/common.h"

namespace relight {

Command add_precompute_command(CLI::App& app, const GlobalOptions& global);
Command add_merge_command(CLI::App& app, const GlobalOptions& global);

}  // namespace relight
