#pragma once
// `relight reference`: path-traced ground truth of a scene (EXR + PNG), resumable (--resume).
#include "app/common.h"

namespace relight {

Command add_reference_command(CLI::App& app, const GlobalOptions& global);

}  // namespace relight
