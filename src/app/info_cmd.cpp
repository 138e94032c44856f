// `relight info` (what a transfer file holds, and its size truncated) and `relight devices`
// (the Vulkan devices, the one relight uses and why the others were rejected).
#include "app/info_cmd.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>

#include "gpu/vulkan.h"
#include "transfer/transfer.h"

namespace relight {

namespace fs = std::filesystem;

namespace {

int cmd_info(const std::string& path, int coeffs, int coeffs_m, bool json) {
  Transfer t = load_transfer(path);
  if (json || coeffs > 0 || coeffs_m > 0) {
    // The size the file would have with F (M) truncated to K: what `precompute --coeffs K`
    // writes, since rows are stored most-important-first.
    double file = static_cast<double>(fs::file_size(path));
    double f_full = static_cast<double>(t.F.bytes()), m_full = static_cast<double>(t.M.bytes());
    if (coeffs > 0) t.F = t.F.truncated(static_cast<size_t>(coeffs));
    if (coeffs_m > 0) t.M = t.M.truncated(static_cast<size_t>(coeffs_m));
    double size = file - f_full - m_full + t.F.bytes() + t.M.bytes();
    if (json) {
      nlohmann::json j = {{"file", path}, {"file_bytes", file}, {"bytes", size}, {"f_bytes", t.F.bytes()},
                          {"m_bytes", t.M.bytes()}, {"f_rows", t.F.rows()}, {"f_coefficients", t.F.coefficients()},
                          {"m_coefficients", t.M.coefficients()}};
      std::printf("%s\n", j.dump().c_str());
      return 0;
    }
    std::printf("%s truncated to K = %d (F), %d (M): %.1f MiB\n", path.c_str(), coeffs, coeffs_m, size / (1 << 20));
  }
  std::printf("%s: relight transfer, format version %u, %.1f MiB\n%s", path.c_str(), kTransferVersion,
              static_cast<double>(fs::file_size(path)) / (1 << 20), describe_transfer(t).c_str());
  return 0;
}

// Lists the Vulkan devices and why each was chosen or rejected; exit 0 when one is usable.
int cmd_devices() {
  std::string why;
  if (!gpu::Context::available(&why)) {
    std::printf("no usable Vulkan device: %s\n", why.c_str());
    return 1;
  }
  gpu::Context ctx;
  for (const auto& d : ctx.devices())
    std::printf("%s %s: %s\n", d.chosen ? "*" : " ", d.name.c_str(), d.reason.c_str());
  std::printf("subgroup size %u, timestamp period %.3g ns\n", ctx.subgroup_size(), ctx.timestamp_period_ns());
  std::printf("shadows: %s\n", ctx.raster() ? "raster shadow maps (rays for lights whose views do not fit)"
                                            : ("shadow rays (no raster shadow maps: " + ctx.raster_note() + ")").c_str());
  std::printf("loads: %s (max %u texels per buffer)\n",
              ctx.texel_loads() ? "texel buffers (a CPU device: storage-buffer loads are lane by lane)" : "storage buffers",
              ctx.max_texel_elements());
  return 0;
}

struct InfoArgs {
  std::string path;
  int coeffs = 0, coeffs_m = 0;
  bool json = false;
};

}  // namespace

Command add_info_command(CLI::App& app, const GlobalOptions&) {
  auto* inf = app.add_subcommand("info", "Summarize a transfer file");
  auto a = std::make_shared<InfoArgs>();
  inf->add_option("transfer", a->path, "Transfer file")->required();
  inf->add_option("--coeffs", a->coeffs, "Also give the size with F rows truncated to K")->check(CLI::Range(1, 1 << 24));
  inf->add_option("--coeffs-m", a->coeffs_m, "... and M rows truncated to K")->check(CLI::Range(1, 1 << 24));
  inf->add_flag("--json", a->json, "Sizes as JSON");
  return {inf, [a] { return cmd_info(a->path, a->coeffs, a->coeffs_m, a->json); }};
}

Command add_devices_command(CLI::App& app, const GlobalOptions&) {
  auto* dev = app.add_subcommand("devices", "List Vulkan devices, the one relight uses and why others were rejected (exit 1: none usable)");
  return {dev, [] { return cmd_devices(); }};
}

}  // namespace relight
