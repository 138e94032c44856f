#pragma once
// What the subcommands share: image options, output writing, timing.
#include <CLI/CLI.hpp>

#include <chrono>
#include <functional>
#include <initializer_list>
#include <memory>
#include <string>

#include "core/display.h"
#include "core/image.h"
#include "scene/scene.h"
#include "transfer/transfer.h"

namespace relight {
namespace gpu {
class Context;
class GpuDisplay;
}  // namespace gpu

// The options every subcommand sees (given before or after the subcommand's name).
struct GlobalOptions {
  int threads = 0;     // --threads (0: all cores; main applies it)
  bool quiet = false;  // -q/--quiet: no progress bar
};

// A subcommand as main() runs it. Each *_cmd.cpp registers its own (add_<name>_command(app,
// global): its options, help texts and defaults on `app`) and returns it: `app` is the
// subcommand (given when *app is true), `run` runs it once the command line is parsed (reading
// the global options then) and returns the exit status. An exception out of `run` is one line
// on stderr and exits `error_status` (compare: 2, its 1 meaning the images differ).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
  int error_status = 1;
};

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The check for a floating-point option: a finite number in [lo, hi]. (CLI11's Range and
// NonNegativeNumber let NaN through, every comparison with it being false: `compare --fail nan`
// would pass any image.)
CLI::Validator finite_in(double lo, double hi);

// The check for a rect-sample count, after CLI::Range(1, kMaxRectSamples) (or from 0 with
// `zero`, then 0 passes: "off"): a square (a side x side grid), else an error naming the squares
// either side of it.
CLI::Validator rect_samples_square_check(bool zero = false);

// --width and --height (each in [1, Film::kMaxSize]; 0 when not given); `film_default` says what
// the film is without them ("the scene's film", "the transfer's film").
void add_film_size(CLI::App* app, int& width, int& height, const std::string& film_default);

// Options every image-producing subcommand shares.
struct ImageOptions {
  int width = 0, height = 0;
  std::string png;  // empty: beside the EXR (no_png: none); else a .png path
  bool no_png = false;
  DisplayOptions display;
  // `film_default`: what the film size is without --width/--height ("the scene's", "the transfer's").
  void add(CLI::App* app, const std::string& film_default);
};

// Loads a transfer, fails unless it was made for `scene`, and truncates F (M) rows to their
// most important `coeffs` (`coeffs_m`) coefficients when those are > 0.
Transfer load_checked_transfer(const std::string& path, const Scene& scene, int coeffs, int coeffs_m);
// The film size to load a scene at for relighting it with the transfer at `transfer`: --width and
// --height where either is given (the scene's film otherwise keeps the other), else the size the
// transfer was precomputed at, so a render needs no size repeated from its precompute.
LoadOptions relight_film(const std::string& transfer, int width, int height);
// Where the scene has an environment that frames will not carry: precompute without its
// environment part (`transfer` null), or a transfer made without one.
void warn_if_environment(const Scene& scene, const Transfer* transfer);

// Fails (naming `key`) unless `path` ends in `ext` (case aside): an output named like an input
// (a scene, a transfer, the EXR beside it) would replace it.
void check_extension(const std::string& path, const std::string& ext, const std::string& key);
// Whether two paths name one file (existing or not: compared as absolute, normalized paths).
bool same_file(const std::string& a, const std::string& b);
// Fails (naming `key`) unless `path` ends in .exr.
void check_exr_path(const std::string& path, const std::string& key = "");

// Writes display PNGs of the beauty (R, G, B) of images: through OCIO's GPU shader when a
// Vulkan context is given (compiled once), else OCIO's CPU processor.
class PngWriter {
 public:
  PngWriter(const DisplayOptions& options, const gpu::Context* gpu);
  ~PngWriter();
  void write(const std::string& path, const Image& image);
  const Display& display() const { return display_; }

 private:
  Display display_;
  std::unique_ptr<gpu::GpuDisplay> gpu_;
};

// EXR with all AOVs, then the PNG preview of the beauty beside it (unless io.no_png).
void write_outputs(const Image& img, const std::string& out, const ImageOptions& io, bool quiet,
                   const gpu::Context* gpu_ctx = nullptr, const ExrAttributes& attributes = {});

// Options of `sub` that would do nothing in this run: the first one given fails, saying `why`.
void refuse_given(CLI::App* sub, std::initializer_list<const char*> options, const std::string& why);

class ByteWriter;
// Every parameter of `lights` that changes their light, in order (for content hashes).
void put_lights(ByteWriter& w, const std::vector<Light>& lights);

}  // namespace relight
