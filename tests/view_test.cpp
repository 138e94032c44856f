// `relight view` as a person uses it: the real window under Xvfb (xvfb-run), driven by replayed
// events (--replay), its screenshots read back and compared with `relight render` of the same
// rig; and one real-input session driven by xdotool (a drag moves a light). Skipped (reported
// as such by ctest) where xvfb-run, or xdotool, is not installed.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <thread>

#include "scene/scene.h"
#include "test_util.h"
#include "ui/view.h"
#include "ui/viewport.h"

namespace relight {
namespace {

constexpr int kSize = 160;  // the transfer's film (square, as the Cornell box's)

std::string relight_bin() { return RELIGHT_BINARY; }
std::string cornell() { return test::source_dir() + "/scenes/cornell_box.json"; }

bool have(const char* tool) { return std::system((std::string("command -v ") + tool + " >/dev/null 2>&1").c_str()) == 0; }

struct Proc {
  int status = -1;
  std::string out;  // stdout and stderr
};

Proc run(const std::string& command) {
  Proc r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  return r;
}

// One transfer for every test of this process (made once, in the temp area, removed at exit:
// ctest runs each test in a process of its own, so one left behind per test would pile up).
struct TempTransfer {
  std::string path;
  ~TempTransfer() {
    if (path.empty()) return;
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};
const std::string& transfer() {
  static TempTransfer file;
  std::string& path = file.path;
  if (path.empty()) {
    path = (std::filesystem::temp_directory_path() / ("relight_view_test_" + std::to_string(::getpid()) + ".xfer")).string();
    const Proc r = run(relight_bin() + " -q precompute " + cornell() + " -o " + path + " --width " + std::to_string(kSize) +
                      " --height " + std::to_string(kSize) + " --gather 1024 --paths 64 --gather-paths 32");
    if (r.status != 0) ADD_FAILURE() << r.out;
  }
  return path;
}

struct Rgb {
  int width = 0, height = 0;
  std::vector<uint8_t> px;  // RGB
  int at(int x, int y, int c) const { return px[(size_t(y) * width + x) * 3 + c]; }
};

Rgb read_rgb(const std::string& path) {
  Rgb img;
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    ADD_FAILURE() << "cannot read " << path;
    return img;
  }
  const OIIO::ImageSpec& spec = in->spec();
  img.width = spec.width, img.height = spec.height;
  std::vector<uint8_t> all(size_t(spec.width) * spec.height * spec.nchannels);
  in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, all.data());
  img.px.resize(size_t(spec.width) * spec.height * 3);
  for (size_t i = 0; i < size_t(spec.width) * spec.height; ++i)
    for (int c = 0; c < 3; ++c) img.px[3 * i + c] = all[i * spec.nchannels + std::min(c, spec.nchannels - 1)];
  return img;
}

// The frame's region of a window screenshot (at 1:1).
Rgb viewport(const Rgb& shot) {
  Rgb v;
  v.width = v.height = kSize;
  v.px.resize(size_t(kSize) * kSize * 3);
  if (shot.width < ui::kFrameLeft + kSize || shot.height < ui::kFrameTop + kSize) {
    ADD_FAILURE() << "screenshot " << shot.width << "x" << shot.height << " smaller than the frame's place";
    return v;
  }
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      for (int c = 0; c < 3; ++c) v.px[(size_t(y) * kSize + x) * 3 + c] = uint8_t(shot.at(ui::kFrameLeft + x, ui::kFrameTop + y, c));
  return v;
}

struct Diff {
  int max = 0;
  double mean = 0, over2 = 0;  // mean |a - b| in 8-bit levels; share of values more than 2 levels off
};
Diff diff(const Rgb& a, const Rgb& b) {
  Diff d;
  if (a.px.size() != b.px.size() || a.px.empty()) {
    d.max = 256;
    return d;
  }
  for (size_t i = 0; i < a.px.size(); ++i) {
    const int e = std::abs(int(a.px[i]) - int(b.px[i]));
    d.max = std::max(d.max, e);
    d.mean += e;
    d.over2 += e > 2;
  }
  d.mean /= double(a.px.size());
  d.over2 /= double(a.px.size());
  return d;
}

// Runs `relight view` on the Cornell box under Xvfb with `events` (the "events" array's JSON).
Proc view(const test::TempDir& dir, const std::string& events, const std::string& extra = "") {
  const std::string file = dir.write("events.json", "{\"events\": " + events + "}");
  return run("xvfb-run -a -s '-screen 0 1280x1024x24' " + relight_bin() + " view " + cornell() + " --transfer " +
             transfer() + " --replay " + file + " --save " + (dir / "saved.json").string() + " --validation " + extra);
}

Vec2 marker(const std::string& light) {
  Scene s = load_scene(cornell(), {kSize, kSize, 0});
  for (const Light& l : s.lights)
    if (l.name == light) {
      const auto m = ui::project(s.camera, kSize, kSize, l.position);
      if (m) return *m;
    }
  ADD_FAILURE() << light << " has no marker in the frame";
  return {};
}

Light saved_light(const std::string& scene, const std::string& name) {
  Scene s = load_scene(scene, {kSize, kSize, 0});
  for (const Light& l : s.lights)
    if (l.name == name) return l;
  ADD_FAILURE() << name << " not in " << scene;
  return {};
}

#define NEED_XVFB() \
  if (!have("xvfb-run")) GTEST_SKIP() << "xvfb-run is not installed (scripts/bootstrap.sh installs it)"

TEST(View, WithoutADisplayItSaysUseRender) {
  const Proc r = run("env -u DISPLAY -u WAYLAND_DISPLAY " + relight_bin() + " view " + cornell() + " --transfer " + transfer());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("relight render"), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << "one line: " << r.out;
}

TEST(View, ABadEventsFileIsOneLineNamingTheEvent) {
  NEED_XVFB();
  test::TempDir dir;
  const Proc r = view(dir, R"([{"select": "warm_spot"}, {"jump": 3}])");
  EXPECT_NE(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("events[1]"), std::string::npos) << r.out;
}

// The issue's own check: select the warm spot, drag it across the frame over 60 frames,
// screenshot: the spot moved (its marker where the drag ended, its light elsewhere), exit 0,
// and --stats reports the drag.
TEST(View, DraggingTheWarmSpotMovesIt) {
  NEED_XVFB();
  test::TempDir dir;
  const Vec2 from = marker("warm_spot"), to{from.x - 70, from.y + 40};
  char events[1024];
  std::snprintf(events, sizeof events,
                R"([{"screenshot": "%s"}, {"select": "warm_spot"},
                    {"drag": {"from": [%.2f, %.2f], "to": [%.2f, %.2f], "frames": 60}},
                    {"screenshot": "%s"}, {"save": "%s"}])",
                (dir / "before.png").c_str(), from.x, from.y, to.x, to.y, (dir / "after.png").c_str(),
                (dir / "saved.json").c_str());
  const Proc r = view(dir, events, "--stats");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("view: dragging frames: 60,"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("view: refined frame after a drag ends"), std::string::npos) << r.out;
  // Progressive refinement: the drag ran at the cheaper level, whose error against the refined
  // frame of the same rig is measured (and small: a prefix of each row's most important terms).
  EXPECT_NE(r.out.find("view: dragging level: K=64/64"), std::string::npos) << r.out;
  const size_t e = r.out.find("beauty relRMSE median ");
  ASSERT_NE(e, std::string::npos) << r.out;
  const double level_error = std::atof(r.out.c_str() + e + 22);
  EXPECT_GT(level_error, 0.0) << "the dragging level is the full frame";
  EXPECT_LT(level_error, 0.1) << r.out;
  EXPECT_NE(r.out.find("view: lights panel: ceiling_point, warm_spot"), std::string::npos) << r.out;
  // Where the drag ended, the saved spot's marker is (within a pixel: image-plane move).
  Scene s = load_scene(cornell(), {kSize, kSize, 0});
  const Light moved = saved_light((dir / "saved.json").string(), "warm_spot");
  const auto m = ui::project(s.camera, kSize, kSize, moved.position);
  ASSERT_TRUE(m);
  EXPECT_NEAR(m->x, to.x, 1.0) << "marker x";
  EXPECT_NEAR(m->y, to.y, 1.0) << "marker y";
  // And the frame changed where its light fell.
  const Diff d = diff(viewport(read_rgb((dir / "before.png").string())), viewport(read_rgb((dir / "after.png").string())));
  EXPECT_GT(d.mean, 1.0) << "the frame did not change";
}

// A rect light added and dragged: the dragging level shades it with --drag-rect-samples (its
// name in --stats says so); with 1 sample the drag's frame is further from the refined one
// than with 16 (the same drag, the other cuts the same: only the rect light's samples differ);
// a count that is not a square is refused before the window opens.
TEST(View, ADraggedRectLightTakesTheDraggingLevelsSamples) {
  NEED_XVFB();
  test::TempDir dir;
  // (wait: the refined frame's 4 passes of 4 samples, --refine-rect-samples)
  const char* events = R"([{"add": "rect"}, {"drag": {"from": [250, 150], "to": [300, 170], "frames": 8}}, {"wait": 6}])";
  auto level_error = [&](const Proc& r) {
    const size_t e = r.out.find("beauty relRMSE median ");
    EXPECT_NE(e, std::string::npos) << r.out;
    return e == std::string::npos ? 0.0 : std::atof(r.out.c_str() + e + 22);
  };
  const Proc nine = view(dir, events, "--stats --drag-rect-samples 9");
  ASSERT_EQ(nine.status, 0) << nine.out;
  EXPECT_NE(nine.out.find("view: dragging level: K=64/64, pixel rate, 256 maps, 2x2 indirect, 9 rect samples"),
            std::string::npos) << nine.out;
  const Proc one = view(dir, events, "--stats --drag-rect-samples 1"), all = view(dir, events, "--stats --drag-rect-samples 16");
  ASSERT_EQ(one.status, 0) << one.out;
  ASSERT_EQ(all.status, 0) << all.out;
  EXPECT_GT(level_error(one), 1.2 * level_error(all)) << one.out << all.out;
  const Proc bad = view(dir, events, "--drag-rect-samples 5");
  EXPECT_NE(bad.status, 0) << bad.out;
  EXPECT_NE(bad.out.find("square"), std::string::npos) << bad.out;
}

// Once a rect light's drag ends, full quality's 16 samples come in 4 a frame (--refine-rect-samples
// 4, the default): the first refined frame is further from `relight render`'s frame of the saved
// rig than the last, which is that frame (within 2 levels nearly everywhere); --stats times the
// refinement and counts its frames. With 0 the first refined frame is the last; a count that is
// not a square is refused.
TEST(View, ARectLightRefinesProgressivelyOnceItsDragEnds) {
  NEED_XVFB();
  test::TempDir dir;
  // (g: the lights' markers off the frame before the screenshots)
  const std::string first = (dir / "first.png").string(), last = (dir / "last.png").string(),
                    saved = (dir / "saved.json").string(), exr = (dir / "render.exr").string();
  const std::string events = R"([{"key": "g"}, {"add": "rect"}, {"drag": {"from": [250, 150], "to": [300, 170], "frames": 6}},
                                 {"screenshot": ")" + first + R"("}, {"wait": 6}, {"screenshot": ")" + last +
                             R"("}, {"save": ")" + saved + R"("}])";
  const Proc r = view(dir, events, "--stats");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("view: refinement complete after a drag ends: median"), std::string::npos) << r.out;
  const Proc rr = run(relight_bin() + " -q render " + saved + " --transfer " + transfer() + " -o " + exr);
  ASSERT_EQ(rr.status, 0) << rr.out;
  const Rgb render = read_rgb((dir / "render.png").string());
  const Diff d_last = diff(viewport(read_rgb(last)), render), d_first = diff(viewport(read_rgb(first)), render);
  EXPECT_LE(d_last.over2, 0.001) << "max " << d_last.max << ", mean " << d_last.mean;
  EXPECT_GT(d_first.mean, 3 * d_last.mean + 0.2) << "the first refined frame has 4 samples of 16";
  EXPECT_NE(r.out.find(", in 4 frames"), std::string::npos) << r.out;
  const Proc at_once = view(dir, events, "--refine-rect-samples 0 --stats");
  ASSERT_EQ(at_once.status, 0) << at_once.out;
  EXPECT_NE(at_once.out.find(", in 1 frames"), std::string::npos) << at_once.out;
  const Diff d0 = diff(viewport(read_rgb(first)), render);
  EXPECT_LE(d0.over2, 0.001) << "--refine-rect-samples 0: the first refined frame is full quality";
  const Proc bad = view(dir, events, "--refine-rect-samples 8");
  EXPECT_NE(bad.status, 0) << bad.out;
  EXPECT_NE(bad.out.find("square"), std::string::npos) << bad.out;
}

// After the edits, the viewport shows what `relight render` makes of the saved rig (same display
// transform; the window's copy is 8 bits): within 2 levels of 255 nearly everywhere.
TEST(View, TheViewportIsTheRenderOfTheSavedRig) {
  NEED_XVFB();
  test::TempDir dir;
  const std::string shot = (dir / "shot.png").string(), saved = (dir / "saved.json").string();
  const Proc r = view(dir, R"([{"key": "g"}, {"select": "warm_spot"}, {"set": {"intensity": 0.6, "coneAngle": 30}},
                              {"select": "ceiling_point"}, {"set": {"temperature": 3200}},
                              {"save": ")" + saved + R"("}, {"screenshot": ")" + shot + R"("}])");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string exr = (dir / "render.exr").string();
  const Proc rr = run(relight_bin() + " -q render " + saved + " --transfer " + transfer() + " -o " + exr);
  ASSERT_EQ(rr.status, 0) << rr.out;
  const Diff d = diff(viewport(read_rgb(shot)), read_rgb((dir / "render.png").string()));
  EXPECT_LE(d.over2, 0.001) << "max " << d.max << ", mean " << d.mean;
  EXPECT_LE(d.mean, 0.5) << "max " << d.max;
}

// The GPU path makes the viewport's pixels on the device (the frame is not read back); they are
// the host's (--host-display: read back, then ui::frame_to_bgra with OCIO's CPU processor) for
// every per-frame AOV, exposure and Raw, and the static AOVs (made on the host either way).
TEST(View, TheDeviceDisplayIsTheHostDisplay) {
  NEED_XVFB();
  const char* looks[] = {R"({"look": {"exposure": 0}})", R"({"look": {"exposure": 1.3}})",
                         R"({"look": {"aov": "direct", "raw": true}})",
                         R"({"look": {"aov": "indirect", "raw": false, "exposure": -0.5}})",
                         R"({"look": {"aov": "albedo"}})", R"({"look": {"aov": "beauty", "exposure": 3}})"};
  test::TempDir dir;
  auto p = [&](const std::string& mode, size_t i) { return (dir / (mode + std::to_string(i) + ".png")).string(); };
  for (const std::string mode : {"device", "host"}) {
    std::string events = R"([{"key": "g"}, {"select": "warm_spot"}, {"set": {"intensity": 0.8}})";
    for (size_t i = 0; i < std::size(looks); ++i)
      events += std::string(", ") + looks[i] + R"(, {"screenshot": ")" + p(mode, i) + R"("})";
    // (The last look is beauty: made on the device unless --host-display.)
    const Proc r = view(dir, events + "]", mode == "host" ? "--host-display --stats" : "--stats");
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("viewport pixels were made on the " + mode), std::string::npos) << r.out;
  }
  for (size_t i = 0; i < std::size(looks); ++i) {
    const Rgb device = viewport(read_rgb(p("device", i))), host = viewport(read_rgb(p("host", i)));
    const Diff d = diff(device, host);
    // Measured with the built-in config: identical to the bit (OCIO's shader against its CPU
    // processor may round a value the other way: one level allowed).
    EXPECT_LE(d.max, 1) << looks[i] << ": mean " << d.mean;
    EXPECT_LE(d.mean, 0.02) << looks[i];
    if (i > 0) {
      EXPECT_GT(diff(device, viewport(read_rgb(p("device", i - 1)))).mean, 0.5) << looks[i] << " changed nothing";
    }
  }
}

// A muted light leaves the frame as if it were off; unmuting brings it back to the bit.
TEST(View, AMutedLightLeavesTheFrameUnchangedByIt) {
  NEED_XVFB();
  test::TempDir dir;
  auto p = [&](const char* n) { return (dir / n).string(); };
  const Proc r = view(dir, R"([{"key": "g"}, {"screenshot": ")" + p("lit.png") + R"("},
    {"mute": "warm_spot"}, {"screenshot": ")" + p("muted.png") + R"("},
    {"mute": "warm_spot"}, {"screenshot": ")" + p("unmuted.png") + R"("},
    {"select": "warm_spot"}, {"set": {"enabled": false}}, {"screenshot": ")" + p("off.png") + R"("}])");
  ASSERT_EQ(r.status, 0) << r.out;
  const Rgb lit = viewport(read_rgb(p("lit.png"))), muted = viewport(read_rgb(p("muted.png")));
  EXPECT_EQ(diff(muted, viewport(read_rgb(p("off.png")))).max, 0) << "muted = off";
  EXPECT_EQ(diff(lit, viewport(read_rgb(p("unmuted.png")))).max, 0) << "unmuted = lit, to the bit";
  EXPECT_GT(diff(lit, muted).mean, 0.5) << "muting the warm spot changed nothing";
}

// Edits undone return the frame to the bit.
TEST(View, UndoReturnsTheFrameToTheBit) {
  NEED_XVFB();
  test::TempDir dir;
  auto p = [&](const char* n) { return (dir / n).string(); };
  const Vec2 m = marker("warm_spot");
  char drag[256];
  std::snprintf(drag, sizeof drag, R"({"drag": {"from": [%.2f, %.2f], "to": [%.2f, %.2f], "frames": 12}})", m.x, m.y,
                m.x + 30, m.y - 20);
  const Proc r = view(dir, std::string(R"([{"key": "g"}, {"screenshot": ")") + p("a.png") + R"("},
    {"select": "warm_spot"}, )" + drag + R"(, {"set": {"intensity": 2}}, {"screenshot": ")" + p("edited.png") + R"("},
    {"undo": true}, {"key": "ctrl+z"}, {"screenshot": ")" + p("b.png") + R"("}])");
  ASSERT_EQ(r.status, 0) << r.out;
  const Rgb a = viewport(read_rgb(p("a.png")));
  EXPECT_GT(diff(a, viewport(read_rgb(p("edited.png")))).mean, 0.5) << "the edits changed nothing";
  EXPECT_EQ(diff(a, viewport(read_rgb(p("b.png")))).max, 0) << "two undos: the frame as it was";
}

// An open scene under a sky (a floor and a ball, no lights) and its transfer with the
// environment part, in `dir`: open.json, sky.exr, open.xfer.
void open_sky_scene(const test::TempDir& dir) {
  // A sky map: dim below, bright blue above, and a warm patch (so a turn shows).
  Image sky(64, 32, {"R", "G", "B"});
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      const float up = 1 - (y + 0.5f) / 32, warm = (x > 8 && x < 20 && y > 6 && y < 14) ? 6.0f : 0.0f;
      sky.at(x, y, 0) = 0.1f + 0.3f * up + warm, sky.at(x, y, 1) = 0.1f + 0.5f * up + 0.6f * warm,
      sky.at(x, y, 2) = 0.1f + 0.9f * up;
    }
  write_exr(dir / "sky.exr", sky, "lin_rec709");
  const std::string scene = dir.write("open.json", R"({
  "camera": {"position": [0, 1.2, 3.6], "target": [0, 0.4, 0], "fov": 40},
  "film": {"width": 160, "height": 160, "spp": 4},
  "materials": {"floor": {"baseColor": [0.6, 0.55, 0.5], "roughness": 1.0},
                "ball": {"baseColor": [0.9, 0.9, 0.9], "roughness": 0.6}},
  "geometry": [
    {"shape": "quad", "material": "floor", "corners": [[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]]},
    {"shape": "sphere", "center": [0, 0.5, 0], "radius": 0.5, "segments": 48, "material": "ball"}],
  "lights": [],
  "environment": {"file": "sky.exr", "intensity": 1}
})");
  const Proc pre = run(relight_bin() + " -q precompute " + scene + " -o " + (dir / "open.xfer").string() +
                       " --gather 256 --paths 16 --gather-paths 8 --env-order 3 --env-paths 64");
  ASSERT_EQ(pre.status, 0) << pre.out;
}

// The environment panel, replayed: an open scene under a sky (a transfer with its environment
// part); the viewport equals `relight render` of the scene; rotating the environment changes
// the frame, and undoing the turn or rotating it back returns it to the bit; off leaves the
// local lights alone (here none: black); the irradiance preview differs from PRT (no shadows, no
// bounces) but not by much.
TEST(View, TheEnvironmentPanelRotatesAndSwitchesTheEnvironment) {
  NEED_XVFB();
  test::TempDir dir;
  ASSERT_NO_FATAL_FAILURE(open_sky_scene(dir));
  const std::string scene = (dir / "open.json").string(), xfer = (dir / "open.xfer").string();
  auto p = [&](const char* n) { return (dir / n).string(); };
  const std::string events = dir.write("events.json", std::string(R"({"events": [)") +
      R"({"screenshot": ")" + p("a.png") + R"("}, {"environment": {"rotation": 120}}, {"screenshot": ")" + p("turned.png") +
      R"("}, {"undo": true}, {"screenshot": ")" + p("undone.png") + R"("}, {"redo": true},
      {"environment": {"rotation": 0}}, {"screenshot": ")" + p("back.png") + R"("},
      {"environment": {"enabled": false}}, {"screenshot": ")" + p("off.png") + R"("},
      {"environment": {"enabled": true, "mode": "irradiance"}}, {"screenshot": ")" + p("preview.png") + R"("}]})");
  const Proc r = run("xvfb-run -a -s '-screen 0 1280x1024x24' " + relight_bin() + " view " + scene + " --transfer " + xfer +
                     " --replay " + events + " --validation --stats");
  ASSERT_EQ(r.status, 0) << r.out;
  const Rgb a = viewport(read_rgb(p("a.png")));
  const Proc rr = run(relight_bin() + " -q render " + scene + " --transfer " + xfer + " -o " + p("render.exr"));
  ASSERT_EQ(rr.status, 0) << rr.out;
  const Diff d = diff(a, read_rgb(p("render.png")));
  EXPECT_LE(d.max, 1) << "the viewport against relight render: mean " << d.mean;
  EXPECT_GT(diff(a, viewport(read_rgb(p("turned.png")))).mean, 1.0) << "turning the environment changed nothing";
  EXPECT_EQ(diff(a, viewport(read_rgb(p("undone.png")))).max, 0) << "the turn undone: the frame as it was";
  EXPECT_EQ(diff(a, viewport(read_rgb(p("back.png")))).max, 0) << "turned back: the frame as it was";
  const Rgb off = viewport(read_rgb(p("off.png")));
  EXPECT_EQ(*std::max_element(off.px.begin(), off.px.end()), 0) << "no lights, environment off: black";
  const Diff pv = diff(a, viewport(read_rgb(p("preview.png"))));
  EXPECT_GT(pv.mean, 0.2) << "the preview is PRT";
  EXPECT_LT(pv.mean, 20) << "the preview is far from PRT";
}

// The environment's look is a session edit: edited (one edit undone), saved, and the saved scene
// rendered by `relight render` is the viewport (as the saved rig's test: within 2 levels nearly
// everywhere); the same in a shot session, whose keyframe renders on the farm as the window showed it.
TEST(View, TheSavedEnvironmentLookRendersAsTheViewport) {
  NEED_XVFB();
  test::TempDir dir;
  ASSERT_NO_FATAL_FAILURE(open_sky_scene(dir));
  const std::string scene = (dir / "open.json").string(), xfer = (dir / "open.xfer").string();
  auto p = [&](const char* n) { return (dir / n).string(); };
  auto read_json = [](const std::string& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  };
  // A scene session.
  {
    const std::string events = dir.write("events.json", R"({"events": [
      {"environment": {"intensity": 0.6, "exposure": 0.5, "tint": [1, 0.8, 0.6], "rotation": 75}},
      {"environment": {"enabled": false}}, {"undo": true},
      {"save": "saved.json"}, {"screenshot": "shot.png"}]})");
    const Proc r = run("xvfb-run -a -s '-screen 0 1280x1024x24' " + relight_bin() + " view " + scene + " --transfer " +
                       xfer + " --replay " + events + " --validation");
    ASSERT_EQ(r.status, 0) << r.out;
    const nlohmann::json env = read_json(p("saved.json"))["environment"];
    EXPECT_EQ(env, nlohmann::json({{"file", "sky.exr"}, {"intensity", 0.6}, {"rotation", 75}, {"exposure", 0.5},
                                   {"tint", {1, 0.8, 0.6}}}));
    const Proc rr = run(relight_bin() + " -q render " + p("saved.json") + " --transfer " + xfer + " -o " + p("render.exr"));
    ASSERT_EQ(rr.status, 0) << rr.out;
    const Diff d = diff(viewport(read_rgb(p("shot.png"))), read_rgb(p("render.png")));
    EXPECT_LE(d.over2, 0.001) << "max " << d.max << ", mean " << d.mean;
    EXPECT_LE(d.mean, 0.5) << "max " << d.max;
    // (and the edit shows: the scene as it was renders otherwise)
    const Proc ro = run(relight_bin() + " -q render " + scene + " --transfer " + xfer + " -o " + p("original.exr"));
    ASSERT_EQ(ro.status, 0) << ro.out;
    EXPECT_GT(diff(read_rgb(p("original.png")), read_rgb(p("render.png"))).mean, 1.0) << "the edit changed nothing";
  }
  // A shot session at frame 5 of a shot that turns the sky: the look keyed at 5.
  {
    dir.write("turn.shot.json", R"({"scene": "open.json", "transfer": "open.xfer", "frames": {"start": 1, "end": 9},
      "output": "frames/turn.####.exr", "png": true,
      "environment": {"rotation": {"axis": [0, 1, 0],
                                   "angle": {"keys": [{"frame": 1, "value": 0}, {"frame": 9, "value": 160}]}}}})");
    const std::string events = dir.write("shot_events.json", R"({"events": [
      {"environment": {"rotation": 40, "tint": [0.7, 0.9, 1], "intensity": 1.4}},
      {"save": "keyed.shot.json"}, {"screenshot": "shot5.png"}]})");
    const Proc r = run("xvfb-run -a -s '-screen 0 1280x1024x24' " + relight_bin() + " view " + p("turn.shot.json") +
                       " --frame 5 --replay " + events + " --save " + p("keyed.shot.json") + " --validation");
    ASSERT_EQ(r.status, 0) << r.out;
    const nlohmann::json env = read_json(p("keyed.shot.json"))["environment"];
    ASSERT_EQ(env["rotation"]["angle"]["keys"].size(), 3u) << env.dump();
    EXPECT_EQ(env["rotation"]["angle"]["keys"][1], nlohmann::json({{"frame", 5}, {"value", 40}}));
    const Proc rr = run(relight_bin() + " -q render " + p("keyed.shot.json") + " --frames 5");
    ASSERT_EQ(rr.status, 0) << rr.out;
    const Diff d = diff(viewport(read_rgb(p("shot5.png"))), read_rgb(p("frames/turn.0005.png")));
    EXPECT_LE(d.over2, 0.001) << "max " << d.max << ", mean " << d.mean;
    EXPECT_LE(d.mean, 0.5) << "max " << d.max;
    const Proc ro = run(relight_bin() + " -q render " + p("turn.shot.json") + " --frames 5 -o " + p("before/turn.####.exr"));
    ASSERT_EQ(ro.status, 0) << ro.out;
    EXPECT_GT(diff(read_rgb(p("before/turn.0005.png")), read_rgb(p("frames/turn.0005.png"))).mean, 1.0)
        << "the keyframe changed nothing";
  }
}

// Real input: the X server gets mouse and key events from xdotool, as from a person. Dragging
// the warm spot's marker moves the light; ctrl+s saves, ctrl+q quits.
TEST(View, XdotoolDragMovesALight) {
  NEED_XVFB();
  if (!have("xdotool") || !have("Xvfb")) GTEST_SKIP() << "xdotool or Xvfb is not installed";
  test::TempDir dir;
  const std::string saved = (dir / "saved.json").string(), display_file = (dir / "display").string();
  // The server picks a free display and writes its number once it is ready (-displayfd): a
  // number of the test's own choosing could be one xvfb-run -a gave a GUI test running beside
  // it, whose window the drag would then hit.
  const std::string xvfb =
      "Xvfb -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp 3>" + display_file + " >/dev/null 2>&1 & echo $!";
  const Proc server = run(xvfb);
  const std::string server_pid = server.out.substr(0, server.out.find('\n'));
  std::string display;
  for (int i = 0; i < 300 && display.empty(); ++i) {
    std::ifstream f(display_file);
    std::string number;
    if (std::getline(f, number) && !number.empty() && !f.eof()) display = ":" + number;  // (a whole line)
    if (display.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  struct KillServer {
    std::string pid;
    ~KillServer() { run("kill " + pid + " 2>/dev/null"); }
  } kill_server{server_pid};
  ASSERT_FALSE(display.empty()) << "Xvfb -displayfd wrote no display";
  const std::string env = "DISPLAY=" + display + " ";
  const Proc app = run(env + relight_bin() + " view " + cornell() + " --transfer " + transfer() + " --save " + saved +
                      " --validation >" + (dir / "log").string() + " 2>&1 & echo $!");
  const std::string app_pid = app.out.substr(0, app.out.find('\n'));
  // However the test ends (an ASSERT returns early), the session and the X server go with it.
  struct KillAtExit {
    std::string pids;
    ~KillAtExit() { run("kill " + pids + " 2>/dev/null"); }
  } kill_at_exit{app_pid + " " + server_pid};
  // The window: found by its title, the drag in its own coordinates.
  const Proc found = run(env + "timeout 60 xdotool search --sync --name 'relight view'");
  ASSERT_EQ(found.status, 0) << found.out;
  const std::string wid = found.out.substr(0, found.out.find('\n'));
  // The first frame presented (said on stderr), then a moment more: a fixed wait was too short on
  // a loaded host, where events sent before the session draws arrive in one frame.
  auto log_text = [&] {
    std::ifstream f(dir / "log");
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  // Then until the session is idle (the shader variants a drag needs compiled, 100-250 ms each on
  // lavapipe), so that the drag's events meet short frames. (The test failed now and then, the
  // light not moved, 1 run in about 10 on a 2-vCPU host; the cause is not proven.)
  for (int i = 0; i < 300 && log_text().find("view: idle") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_NE(log_text().find("view: first frame presented"), std::string::npos) << log_text();
  ASSERT_NE(log_text().find("view: idle"), std::string::npos) << log_text();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const Vec2 m = marker("warm_spot");
  const int x0 = ui::kFrameLeft + int(std::lround(m.x)), y0 = ui::kFrameTop + int(std::lround(m.y));
  std::string drag = env + "xdotool mousemove --window " + wid + " " + std::to_string(x0) + " " + std::to_string(y0) +
                     " sleep 0.3 mousedown 1 sleep 0.3";
  for (int k = 1; k <= 10; ++k)
    drag += " mousemove --window " + wid + " " + std::to_string(x0 - 5 * k) + " " + std::to_string(y0 + 3 * k) + " sleep 0.25";
  // (Keys through XTEST to the focused window: GLFW ignores events sent to a window directly.)
  drag += " mouseup 1 sleep 0.5 windowfocus --sync " + wid + " sleep 0.3 key ctrl+s sleep 0.8 key ctrl+q";
  const Proc input = run(drag);
  EXPECT_EQ(input.status, 0) << input.out;
  // Wait for the session to end by itself (ctrl+q after saving: nothing unsaved to ask about).
  bool ended = false;
  for (int i = 0; i < 100 && !ended; ++i) {
    ended = run("kill -0 " + app_pid).status != 0;
    if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  if (!ended) run("kill " + app_pid);
  run("kill " + server_pid);
  std::ifstream log(dir / "log");
  std::stringstream text;
  text << log.rdbuf();
  EXPECT_TRUE(ended) << "ctrl+q did not end the session: " << text.str();
  ASSERT_TRUE(std::filesystem::exists(saved)) << "ctrl+s saved nothing: " << text.str();
  Scene s = load_scene(cornell(), {kSize, kSize, 0});
  const auto moved = ui::project(s.camera, kSize, kSize, saved_light(saved, "warm_spot").position);
  ASSERT_TRUE(moved);
  EXPECT_NEAR(moved->x, m.x - 50, 3.0) << text.str();
  EXPECT_NEAR(moved->y, m.y + 30, 3.0) << text.str();
}

}  // namespace
}  // namespace relight
