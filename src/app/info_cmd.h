#pragma once
// `relight info` (a transfer file summarized) and `relight devices` (the Vulkan devices).
#include "app/common.h"

namespace relight {

Command add_info_command(CLI::App& app, const GlobalOptions& global);
Command add_devices_command(CLI::App& app, const GlobalOptions& global);

}  // namespace relight
