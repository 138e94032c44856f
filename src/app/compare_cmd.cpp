#include "app/compare_cmd.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

#include "app/common.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/image.h"
#include "core/metrics.h"

namespace relight {

namespace fs = std::filesystem;

namespace {

// Channel groups by AOV name: "beauty" = R,G,B; "direct", "indirect", "albedo" = NAME.R/G/B.
std::vector<std::string> channel_list(const std::string& spec) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t comma = spec.find(',', start);
    std::string item = spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item == "beauty") {
      out.insert(out.end(), {"R", "G", "B"});
    } else if (item == "direct" || item == "indirect" || item == "albedo") {
      out.insert(out.end(), {item + ".R", item + ".G", item + ".B"});
    } else if (item == "N") {
      out.insert(out.end(), {"N.X", "N.Y", "N.Z"});
    } else if (!item.empty()) {
      out.push_back(item);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.empty()) fail("", "--channels", "no channels given");
  return out;
}

struct Verdict {
  bool pass = true;
  std::string why;  // the first failed criterion
};

double pixel_threshold(const CompareArgs& a) { return a.fail_abs >= 0 ? a.fail_abs : a.threshold; }

Verdict judge(const ImageMetrics& m, const CompareArgs& a) {
  char buf[160];
  if (m.non_finite) {
    std::snprintf(buf, sizeof buf, "%zu non-finite values", m.non_finite);
    return {false, buf};
  }
  if (a.fail_relative >= 0 && m.rel_rmse > a.fail_relative) {
    std::snprintf(buf, sizeof buf, "relRMSE %.4g > %.4g", m.rel_rmse, a.fail_relative);
    return {false, buf};
  }
  if (a.fail_abs < 0 && a.fail_relative < 0 && a.fail_percent < 0 && m.max_abs > kCompareDefaultFail) {
    std::snprintf(buf, sizeof buf,
                  "max |error| %.4g > 1e-6 (the default: no --fail, --failpercent or --failrelative given)", m.max_abs);
    return {false, buf};
  }
  if (a.fail_abs >= 0 || a.fail_percent >= 0) {
    double allowed = std::max(0.0, a.fail_percent) / 100;
    if (m.over_fraction() > allowed) {
      std::snprintf(buf, sizeof buf, "%.3g%% of pixels differ by more than %.4g (allowed %.3g%%)",
                    100 * m.over_fraction(), m.threshold, 100 * allowed);
      return {false, buf};
    }
  }
  return {};
}

// Amplified |difference| as a PNG: the first three compared channels (or one, as grey), times
// `gain`, sRGB-encoded. A diagnostic picture, not a colour-managed one.
void write_diff_png(const std::string& path, const Image& diff, double gain) {
  std::vector<float> rgb(static_cast<size_t>(diff.width) * diff.height * 3);
  for (size_t p = 0; p < rgb.size() / 3; ++p)
    for (int c = 0; c < 3; ++c) {
      float v = diff.data[p * diff.nc() + std::min(c, diff.nc() - 1)] * static_cast<float>(gain);
      v = std::isfinite(v) ? std::min(v, 1.0f) : 1.0f;
      rgb[3 * p + c] = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
    }
  write_png(path, diff.width, diff.height, rgb);
}

void check_metrics_usable(const ImageMetrics& m, const std::string& ref) {
  if (m.non_finite_reference)
    fail(ref, "", std::to_string(m.non_finite_reference) + " non-finite values in the reference image");
}

nlohmann::json metrics_json(const ImageMetrics& m) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"relrmse", num(m.rel_rmse)}, {"rmse", num(m.rmse)}, {"psnr", std::isfinite(m.psnr) ? m.psnr : 999.0},
          {"mean_ratio", num(m.mean_ratio)}, {"max_abs", num(m.max_abs)}, {"max_at", {m.max_x, m.max_y}},
          {"max_channel", m.max_channel}, {"non_finite", m.non_finite}, {"threshold", m.threshold},
          {"over_pixels", m.over}, {"over_percent", 100 * m.over_fraction()}};
}

// compare_images, with its errors (sizes that differ, a channel one image lacks) naming both files.
ImageMetrics compare_named(const Image& test, const Image& reference, const std::vector<std::string>& channels,
                           double threshold, const std::string& test_path, const std::string& reference_path) {
  try {
    return compare_images(test, reference, channels, threshold);
  } catch (const Error& e) {
    throw Error(test_path + " against " + reference_path + ": " + e.what());
  }
}

int compare_files(const CompareArgs& a) {
  if (!a.diff.empty()) {
    check_exr_path(a.diff, "--diff");
    for (const auto& [input, what] : {std::pair{&a.test, "test"}, std::pair{&a.reference, "reference"}})
      if (same_file(a.diff, *input))
        fail(a.diff, "--diff", std::string("is the ") + what + " image itself: the difference would replace it");
  }
  Image t = read_exr(a.test), r = read_exr(a.reference);
  std::vector<std::string> ch = channel_list(a.channels);
  ImageMetrics m = compare_named(t, r, ch, pixel_threshold(a), a.test, a.reference);
  check_metrics_usable(m, a.reference);
  Verdict v = judge(m, a);
  std::string diff_png;
  if (!a.diff.empty()) {
    Image d = difference_image(t, r, ch);
    write_exr(a.diff, d, "lin_rec709");
    diff_png = fs::path(a.diff).replace_extension(".png").string();
    write_diff_png(diff_png, d, a.amplify);
  }
  if (a.json) {
    nlohmann::json j = metrics_json(m);
    j["test"] = a.test;
    j["reference"] = a.reference;
    j["channels"] = a.channels;
    j["pass"] = v.pass;
    if (!v.pass) j["reason"] = v.why;
    if (!a.diff.empty()) j["diff"] = a.diff, j["diff_png"] = diff_png;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("%s vs %s [%s]: relRMSE %.6g  RMSE %.6g  PSNR %.2f dB  mean ratio %.4f  max |error| %.6g at (%d, %d) %s  "
                "%.3g%% of pixels over %.4g%s%s\n",
                a.test.c_str(), a.reference.c_str(), a.channels.c_str(), m.rel_rmse, m.rmse, m.psnr, m.mean_ratio,
                m.max_abs, m.max_x, m.max_y, m.max_channel.c_str(), 100 * m.over_fraction(), m.threshold,
                v.pass ? "" : "  FAIL: ", v.why.c_str());
  }
  return v.pass ? 0 : 1;
}

// ---- folder mode --------------------------------------------------------------------------

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

// "shot.0012.exr" -> ("shot.####.exr", 12); names without a frame number are their own sequence.
std::pair<std::string, long> sequence_of(const std::string& name) {
  static const std::regex re(R"(^(.*?)(\d+)(\.exr)$)", std::regex::icase);
  std::smatch mm;
  if (std::regex_match(name, mm, re))
    return {mm[1].str() + std::string(mm[2].length(), '#') + mm[3].str(), std::stol(mm[2].str())};
  return {name, 0};
}

std::vector<std::string> exr_names(const std::string& dir) {
  if (!fs::is_directory(dir)) fail(dir, "", "is not a folder");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string n = e.path().filename().string(), ext = e.path().extension().string();
    for (auto& c : ext) c = static_cast<char>(std::tolower(c));
    if (e.is_regular_file() && ext == ".exr") out.push_back(n);
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct Row {
  std::string name, sequence, status;  // status: pass, fail, missing, extra, error
  long frame = 0;
  std::string detail;
  std::optional<ImageMetrics> metrics;
  std::string ref_png, test_png, diff_png;
};

void write_preview(const std::string& path, const Image& img, const Display& display) {
  int r = img.channel("R"), g = img.channel("G"), b = img.channel("B");
  std::vector<float> rgb(static_cast<size_t>(img.width) * img.height * 3, 0.0f);
  for (size_t p = 0; p < rgb.size() / 3; ++p)
    for (int c = 0; c < 3; ++c) {
      int ch = c == 0 ? r : c == 1 ? g : b;
      if (ch < 0) ch = std::min(c, img.nc() - 1);
      rgb[3 * p + c] = img.data[p * img.nc() + ch];
    }
  display.apply(rgb);
  write_png(path, img.width, img.height, rgb);
}

int compare_folders(const CompareArgs& a) {
  std::vector<std::string> test_names = exr_names(a.test), ref_names = exr_names(a.reference);
  std::string report = a.report.empty() ? "compare_report" : a.report;
  fs::create_directories(fs::path(report) / "images");
  Display display(a.display);
  std::vector<std::string> ch = channel_list(a.channels);
  std::map<std::string, bool> in_test;
  for (const auto& n : test_names) in_test[n] = false;
  std::vector<Row> rows;
  size_t n_pass = 0, n_fail = 0, n_error = 0;
  for (const std::string& name : ref_names) {
    Row row;
    row.name = name;
    std::tie(row.sequence, row.frame) = sequence_of(name);
    std::string tp = (fs::path(a.test) / name).string(), rp = (fs::path(a.reference) / name).string();
    if (!in_test.count(name)) {
      row.status = "missing";
      row.detail = "no test image " + tp;
      ++n_fail;
      rows.push_back(row);
      continue;
    }
    in_test[name] = true;
    try {
      Image t = read_exr(tp), r = read_exr(rp);
      ImageMetrics m = compare_named(t, r, ch, pixel_threshold(a), tp, rp);
      check_metrics_usable(m, rp);
      Verdict v = judge(m, a);
      row.metrics = m;
      row.status = v.pass ? "pass" : "fail";
      row.detail = v.why;
      (v.pass ? n_pass : n_fail)++;
      std::string stem = fs::path(name).stem().string();
      row.ref_png = "images/" + stem + ".ref.png";
      row.test_png = "images/" + stem + ".test.png";
      row.diff_png = "images/" + stem + ".diff.png";
      write_preview((fs::path(report) / row.ref_png).string(), r, display);
      write_preview((fs::path(report) / row.test_png).string(), t, display);
      Image d = difference_image(t, r, ch);
      write_exr(fs::path(report) / "images" / (stem + ".diff.exr"), d, "lin_rec709");
      write_diff_png((fs::path(report) / row.diff_png).string(), d, a.amplify);
    } catch (const std::exception& e) {
      row.status = "error";
      row.detail = e.what();
      ++n_error;
    }
    rows.push_back(row);
  }
  for (const auto& [name, matched] : in_test)
    if (!matched) {
      Row row;
      row.name = name;
      std::tie(row.sequence, row.frame) = sequence_of(name);
      row.status = "extra";
      row.detail = "no reference image in " + a.reference;
      ++n_fail;
      rows.push_back(row);
    }
  std::stable_sort(rows.begin(), rows.end(), [](const Row& x, const Row& y) {
    return x.sequence != y.sequence ? x.sequence < y.sequence : x.frame < y.frame;
  });

  // JSON and HTML reports, written atomically.
  nlohmann::json j = {{"test", a.test}, {"reference", a.reference}, {"channels", a.channels},
                      {"pass", n_pass}, {"fail", n_fail}, {"error", n_error}, {"frames", nlohmann::json::array()}};
  for (const Row& r : rows) {
    nlohmann::json e = {{"name", r.name}, {"sequence", r.sequence}, {"frame", r.frame}, {"status", r.status}};
    if (!r.detail.empty()) e["detail"] = r.detail;
    if (r.metrics) e["metrics"] = metrics_json(*r.metrics);
    j["frames"].push_back(e);
  }
  std::string json_path = (fs::path(report) / "report.json").string();
  atomic_write(json_path, [&](const fs::path& tmp) { std::ofstream(tmp) << j.dump(2) << "\n"; });

  std::string html = "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>relight compare</title><style>"
                     "body{font-family:sans-serif;background:#222;color:#ddd}table{border-collapse:collapse}"
                     "td,th{padding:4px 8px;border-bottom:1px solid #444;text-align:left;vertical-align:top}"
                     "img{width:256px;image-rendering:pixelated}.pass{color:#7c7}.fail,.missing,.extra{color:#f77}"
                     ".error{color:#fa4}</style></head><body>\n";
  char buf[512];
  std::snprintf(buf, sizeof buf, "<h1>relight compare</h1><p>test <code>%s</code> against reference <code>%s</code>, "
                "channels %s; %zu pass, %zu fail, %zu error. Diff images: |test &minus; reference| &times; %g.</p>\n",
                html_escape(a.test).c_str(), html_escape(a.reference).c_str(), html_escape(a.channels).c_str(),
                n_pass, n_fail, n_error, a.amplify);
  html += buf;
  std::string current;
  for (const Row& r : rows) {
    if (r.sequence != current) {
      if (!current.empty()) html += "</table>\n";
      current = r.sequence;
      html += "<h2>" + html_escape(current) + "</h2>\n<table><tr><th>frame</th><th>status</th><th>relRMSE</th>"
              "<th>RMSE</th><th>PSNR</th><th>max |error|</th><th>% over</th><th>reference</th><th>test</th>"
              "<th>diff</th></tr>\n";
    }
    html += "<tr><td>" + html_escape(r.name) + "</td><td class=\"" + r.status + "\">" + r.status +
            (r.detail.empty() ? "" : "<br><small>" + html_escape(r.detail) + "</small>") + "</td>";
    if (r.metrics) {
      const ImageMetrics& m = *r.metrics;
      std::snprintf(buf, sizeof buf, "<td>%.4g</td><td>%.4g</td><td>%.2f</td><td>%.4g at (%d, %d) %s</td><td>%.3g</td>",
                    m.rel_rmse, m.rmse, m.psnr, m.max_abs, m.max_x, m.max_y, html_escape(m.max_channel).c_str(),
                    100 * m.over_fraction());
      html += buf;
      html += "<td><img src=\"" + r.ref_png + "\"></td><td><img src=\"" + r.test_png + "\"></td><td><img src=\"" +
              r.diff_png + "\"></td>";
    } else {
      html += "<td colspan=\"8\"></td>";
    }
    html += "</tr>\n";
  }
  if (!current.empty()) html += "</table>\n";
  html += "</body></html>\n";
  std::string html_path = (fs::path(report) / "index.html").string();
  atomic_write(html_path, [&](const fs::path& tmp) { std::ofstream(tmp) << html; });

  for (const Row& r : rows)
    if (r.status != "pass") std::printf("%s: %s%s%s\n", r.name.c_str(), r.status.c_str(), r.detail.empty() ? "" : ": ", r.detail.c_str());
  std::printf("compared %zu images: %zu pass, %zu fail, %zu error; report %s\n", rows.size(), n_pass, n_fail, n_error,
              html_path.c_str());
  if (a.json) std::printf("%s\n", j.dump().c_str());
  if (n_error) return 2;
  return n_fail ? 1 : 0;
}

}  // namespace

int cmd_compare(const CompareArgs& a) {
  for (const std::string* p : {&a.test, &a.reference}) {
    std::error_code ec;
    if (!fs::exists(*p, ec)) fail(*p, "", "not found");
  }
  bool dt = fs::is_directory(a.test), dr = fs::is_directory(a.reference);
  if (dt != dr) fail(dt ? a.reference : a.test, "", dt ? "is a file, the test a folder: give two EXR files or two folders"
                                                      : "is a file, the reference a folder: give two EXR files or two folders");
  // Options for the other mode would do nothing: refused, not ignored.
  if (dt && !a.diff.empty())
    fail(a.diff, "--diff", "is for two files; folders write their differences into the report (--report)");
  if (!dt) {
    if (!a.report.empty()) fail(a.report, "--report", "is for two folders; two files write --diff and print --json");
    for (const auto& [value, option] : {std::pair{&a.display.config, "--ocio"}, std::pair{&a.display.display, "--display"},
                                        std::pair{&a.display.view, "--view"}})
      if (!value->empty()) fail("", option, "is for the previews of two folders' report; two files write none");
    if (a.amplify_given && a.diff.empty()) fail("", "--amplify", "is the gain of the diff PNG: give --diff too");
  }
  return dt ? compare_folders(a) : compare_files(a);
}

}  // namespace relight
