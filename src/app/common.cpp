#include "app/common.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <filesystem>

#include "core/error.h"
#include "core/fileio.h"
#include "scene/shading.h"
#include "transfer/probes.h"
#include "gpu/display_gpu.h"

namespace relight {

namespace fs = std::filesystem;

CLI::Validator rect_samples_square_check(bool zero) {
  return CLI::Validator(
      [zero](std::string& in) -> std::string {
        int n = 0;  // (after the range check: an integer in [zero ? 0 : 1, kMaxRectSamples])
        if (std::from_chars(in.data(), in.data() + in.size(), n).ec != std::errc()) return {};
        if (rect_samples_square(n) || (zero && n == 0)) return {};
        const int below = std::max(1, static_cast<int>(std::floor(std::sqrt(double(n)))));
        return "Value " + in + " is not a square (the samples form a side x side grid): " +
               std::to_string(below * below) + " or " + std::to_string((below + 1) * (below + 1));
      },
      "a square");
}

CLI::Validator finite_in(double lo, double hi) {
  auto text = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  const bool open = hi == std::numeric_limits<double>::max();
  const std::string range = open ? "at least " + text(lo) : text(lo) + " to " + text(hi);
  const std::string outside = open ? "is below " + text(lo) : "is outside " + text(lo) + " to " + text(hi);
  return CLI::Validator(
      [lo, hi, outside](std::string& input) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(input, v)) return "Value " + input + " is not a number";
        if (!std::isfinite(v)) return "Value " + input + " is not a finite number";
        if (v < lo || v > hi) return "Value " + input + " " + outside;
        return {};
      },
      "finite, " + range);
}

void add_film_size(CLI::App* app, int& width, int& height, const std::string& film_default) {
  app->add_option("--width", width, "Film width (default: " + film_default + "; the vertical fov is kept)")
      ->check(CLI::Range(1, Film::kMaxSize));
  app->add_option("--height", height, "Film height (default: " + film_default + ")")->check(CLI::Range(1, Film::kMaxSize));
}

void ImageOptions::add(CLI::App* app, const std::string& film_default) {
  add_film_size(app, width, height, film_default);
  CLI::Option* png_option = app->add_option("--png", png, "Display-referred PNG preview (default: beside the EXR)");
  app->add_flag("--no-png", no_png, "Write no PNG preview")->excludes(png_option);
  app->add_option("--ocio", display.config, "OCIO config for the preview (default: $OCIO, else built-in)");
  app->add_option("--display", display.display, "OCIO display (default: the config's default)");
  app->add_option("--view", display.view, "OCIO view (default: the display's default)");
}

Transfer load_checked_transfer(const std::string& path, const Scene& scene, int coeffs, int coeffs_m) {
  Transfer t = load_transfer(path);
  check_transfer_for(t, scene, path);
  // F cut to --coeffs, or to the precompute's own K (the probe pixels' rows are kept longer),
  // with the truncation probes that divide the cut's bias out of each frame.
  cut_with_probes(t, static_cast<size_t>(coeffs > 0 ? coeffs : std::max(0, t.settings.coeffs)));
  if (coeffs_m > 0) t.M = t.M.truncated(static_cast<size_t>(coeffs_m), t.prior_mean);
  return t;
}

LoadOptions relight_film(const std::string& transfer, int width, int height) {
  if (width > 0 || height > 0) return {width, height, 0};
  const auto [w, h] = transfer_film_size(transfer);
  return {w, h, 0};
}

void warn_if_environment(const Scene& scene, const Transfer* transfer) {
  if (!scene.environment) return;
  if (!transfer)  // (precompute: --env-order 0 was asked for)
    std::fprintf(stderr,
                 "warning: %s: environment: not precomputed (--env-order 0): frames relit with this transfer carry "
                 "the local lights only\n",
                 scene.source.c_str());
  else if (!transfer->env.present())
    std::fprintf(stderr,
                 "warning: %s: environment: the transfer has no environment part (made without an environment or "
                 "with --env-order 0): the frame carries the local lights only; rerun relight precompute to add it\n",
                 scene.source.c_str());
}

namespace {
std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}
}  // namespace

void check_extension(const std::string& path, const std::string& ext, const std::string& key) {
  if (lower_extension(path) != ext) fail(path, key, "must be a " + ext + " file");
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::equivalent(a, b, ec)) return true;  // (links to one file too)
  auto normal = [](const std::string& p) {
    std::error_code e;
    fs::path n = fs::weakly_canonical(fs::absolute(p), e);
    return e ? fs::absolute(p).lexically_normal() : n;
  };
  return normal(a) == normal(b);
}

void check_exr_path(const std::string& out, const std::string& key) {
  if (lower_extension(out) != ".exr") fail(out, key, "output must be an .exr file");
}

PngWriter::PngWriter(const DisplayOptions& options, const gpu::Context* gpu) : display_(options) {
  if (gpu) gpu_ = std::make_unique<gpu::GpuDisplay>(*gpu, display_);
}

PngWriter::~PngWriter() = default;

void PngWriter::write(const std::string& path, const Image& img) {
  int r = img.channel("R"), g = img.channel("G"), b = img.channel("B");
  if (r < 0 || g < 0 || b < 0) fail(path, "", "a PNG preview needs the beauty (R, G, B) channels");
  std::vector<float> rgb(static_cast<size_t>(img.width) * img.height * 3);
  for (size_t i = 0; i < rgb.size() / 3; ++i) {
    const float* px = &img.data[i * static_cast<size_t>(img.nc())];
    rgb[3 * i] = px[r], rgb[3 * i + 1] = px[g], rgb[3 * i + 2] = px[b];
  }
  if (gpu_)
    gpu_->apply(rgb);
  else
    display_.apply(rgb);
  write_png(path, img.width, img.height, rgb);
}

void write_outputs(const Image& img, const std::string& out, const ImageOptions& io, bool quiet,
                   const gpu::Context* gpu_ctx, const ExrAttributes& attributes) {
  PngWriter pngs(io.display, io.no_png ? nullptr : gpu_ctx);  // validates the display first
  write_exr(out, img, pngs.display().input_colorspace(), attributes);
  if (io.no_png) return;
  std::string png = io.png.empty() ? fs::path(out).replace_extension(".png").string() : io.png;
  pngs.write(png, img);
  if (!quiet)
    std::fprintf(stderr, "wrote %s and %s (%s)\n", out.c_str(), png.c_str(), pngs.display().description().c_str());
}

void refuse_given(CLI::App* sub, std::initializer_list<const char*> options, const std::string& why) {
  for (const char* option : options)
    if (sub->get_option(option)->count() > 0) fail("", option, why);
}

void put_lights(ByteWriter& w, const std::vector<Light>& lights) {
  w.put<uint64_t>(lights.size());
  for (const Light& l : lights) {
    w.put(l.type), w.put(l.position), w.put(l.direction), w.put(l.color), w.put(l.intensity);
    w.put(l.exposure), w.put(l.cone_angle), w.put(l.softness), w.put(l.rect_u), w.put(l.rect_v);
    w.put<uint8_t>(l.enabled), w.put<uint8_t>(l.shadows);
  }
}

}  // namespace relight
