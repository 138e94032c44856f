#pragma once
// `relight samples`: a scene's view and gather samples (as precompute makes them), saved or dumped.
#include "app/common.h"

namespace relight {

Command add_samples_command(CLI::App& app, const GlobalOptions& global);

}  // namespace relight
