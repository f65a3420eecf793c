// xiray-bench end to end (the tool run as a subprocess, XIRAY_BINARY_DIR) and its plotting
// module.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/atomic_file.h"
#include "formats/image_io.h"
#include "tools/bench_plot.h"
#include "tools/bench_schedule.h"

namespace {

namespace fs = std::filesystem;

fs::path benchTool() { return fs::path(XIRAY_BINARY_DIR) / "tools" / "xiray-bench"; }

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string item;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  out.push_back(item);
  return out;
}

/// Every number in `j` outside "counters" objects (which count events and may be 0) and the
/// error's "pixelsAbove…" counts (0 when no pixel is that far off).
void collectFigures(const nlohmann::json& j, const std::string& path,
                    std::vector<std::pair<std::string, double>>& out) {
  if (j.is_number()) {
    out.push_back({path, j.get<double>()});
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "counters" && it.key().rfind("pixelsAbove", 0) != 0)
        collectFigures(it.value(), path + "/" + it.key(), out);
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) collectFigures(j[i], path + "/" + std::to_string(i), out);
  }
}

bool isNumberField(const std::string& column) {
  return column != "model" && column != "column" && column != "mode" && column != "image" &&
         column != "heatmap";
}

}  // namespace

TEST_CASE("xiray-bench: a 64² reference and direct run writes every file with finite, positive "
          "figures", "[gpu]") {
  REQUIRE(fs::exists(benchTool()));
  const fs::path out = fs::temp_directory_path() / "xiray_bench_test";
  fs::remove_all(out);
  // A tiny threshold, so that the fraction of pixels above it is positive too.
  const std::string command = benchTool().string() +
                              " builtin:heart --field radial_strain --tf three-band --sizes 64 "
                              "--modes reference,direct --repeat 1 --threshold 1e-7 --quiet "
                              "--compare-seed --out " + out.string();
  CAPTURE(command);
  REQUIRE(run(command) == 0);

  for (const char* name : {"report.md", "results.csv", "results.json", "reference_64.png",
                           "direct_64.png", "diff_direct_64.png", "time_per_frame.png",
                           "error_vs_time.png"}) {
    CAPTURE(name);
    CHECK(fs::exists(out / name));
  }
  for (const char* name : {"reference_64.png", "direct_64.png", "diff_direct_64.png"}) {
    auto image = xiray::readImage(out / name);
    CAPTURE(name);
    REQUIRE(image.ok());
    CHECK(image->width() == 64);
    CHECK(image->height() == 64);
  }
  auto plot = xiray::readImage(out / "time_per_frame.png");
  REQUIRE(plot.ok());
  CHECK(plot->width() == 800);
  CHECK(plot->height() == 560);

  // The CSV: a header and one row per cell; every numeric field present is finite and > 0.
  auto csvText = xiray::readFile(out / "results.csv");
  REQUIRE(csvText.ok());
  std::istringstream csv(*csvText);
  std::string line;
  REQUIRE(std::getline(csv, line));
  const std::vector<std::string> header = splitCsvLine(line);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line))
    if (!line.empty()) rows.push_back(splitCsvLine(line));
  REQUIRE(rows.size() == 2);
  size_t errorFigures = 0;
  for (const auto& row : rows) {
    REQUIRE(row.size() == header.size());
    for (size_t i = 0; i < row.size(); ++i) {
      if (!isNumberField(header[i]) || row[i].empty()) continue;
      CAPTURE(header[i], row[i], row[1]);
      const double v = std::stod(row[i]);
      CHECK(std::isfinite(v));
      CHECK(v > 0.0);
      if (header[i] == "rmse" || header[i] == "psnr_db" || header[i] == "max_abs_error" ||
          header[i] == "fraction_above")
        ++errorFigures;
    }
    const auto col = [&](const std::string& name) {
      for (size_t i = 0; i < header.size(); ++i)
        if (header[i] == name) return row[i];
      FAIL("no column " << name);
      return std::string();
    };
    CHECK(col("width") == "64");
    CHECK(!col("wall_median_s").empty());
    if (col("mode") == "direct") {
      CHECK(!col("gpu_median_ms").empty());
      CHECK(!col("rmse").empty());
      CHECK(col("heatmap") == "diff_direct_64.png");
    }
  }
  CHECK(errorFigures == 4);  // the direct row's RMSE, PSNR, max and fraction

  // The JSON: every figure outside the event counters is finite and > 0.
  auto jsonText = xiray::readFile(out / "results.json");
  REQUIRE(jsonText.ok());
  const nlohmann::json j = nlohmann::json::parse(*jsonText);
  REQUIRE(j["cells"].size() == 2);
  REQUIRE(j["columns"].size() == 2);
  CHECK(j["cells"][1]["mode"] == "direct");
  REQUIRE(j["cells"][1].contains("error"));
  CHECK(j["cells"][1]["error"]["rmse"].get<double>() < 0.1);  // float GPU vs double CPU
  CHECK(j["interleave"] == false);
  CHECK(j["cells"][1]["error"]["pixels"] == 64 * 64);
  const auto aboveThreshold = j["cells"][1]["error"]["pixelsAboveThreshold"].get<double>();
  CHECK(aboveThreshold ==
        Approx(j["cells"][1]["error"]["fractionAboveThreshold"].get<double>() * 64 * 64));
  CHECK(j["cells"][1]["error"]["pixelsAbove0.1"].get<double>() <= aboveThreshold);
  CHECK(j["oneOff"].contains("contextSeconds"));
  std::vector<std::pair<std::string, double>> figures;
  collectFigures(j, "", figures);
  CHECK(figures.size() > 20);
  for (const auto& [path, v] : figures) {
    CAPTURE(path, v);
    CHECK(std::isfinite(v));
    CHECK(v > 0.0);
  }

  auto report = xiray::readFile(out / "report.md");
  REQUIRE(report.ok());
  CHECK(report->find("| 64² px |") != std::string::npos);
  CHECK(report->find("GTX 580") != std::string::npos);
  CHECK(report->find("![difference](diff_direct_64.png)") != std::string::npos);
  fs::remove_all(out);
}

TEST_CASE("xiray-bench --converged: every mode against the converged reference", "[gpu]") {
  REQUIRE(fs::exists(benchTool()));
  const fs::path out = fs::temp_directory_path() / "xiray_bench_converged_test";
  fs::remove_all(out);
  const std::string command = benchTool().string() +
                              " builtin:heart --field radial_strain --tf three-band --sizes 48 "
                              "--modes reference,direct --repeat 1 --quiet --converged --out " +
                              out.string();
  CAPTURE(command);
  REQUIRE(run(command) == 0);
  auto jsonText = xiray::readFile(out / "results.json");
  REQUIRE(jsonText.ok());
  const nlohmann::json j = nlohmann::json::parse(*jsonText);
  REQUIRE(j["cells"].size() == 2);
  for (const nlohmann::json& cell : j["cells"]) {
    CAPTURE(cell["mode"]);
    REQUIRE(cell.contains("convergedError"));
    // Pre-integrated, the same-step reference is within 1e-3 of the converged one, and so is
    // direct; neither is the converged image itself.
    const double rmse = cell["convergedError"]["rmse"].get<double>();
    CHECK(rmse > 0.0);
    CHECK(rmse < 1e-3);
  }
  auto report = xiray::readFile(out / "report.md");
  REQUIRE(report.ok());
  CHECK(report->find("Against the converged reference") != std::string::npos);
  CHECK(report->find("| Reference (CPU) | 48² |") != std::string::npos);
  fs::remove_all(out);
}

TEST_CASE("xiray-bench: usage errors exit 2, an unreadable model exits 1", "[gpu]") {
  const std::string out = (fs::temp_directory_path() / "xiray_bench_usage").string();
  const std::string base = benchTool().string() + " --quiet --out " + out;
  CHECK(run(base + " builtin:heart --modes nonsense 2> /dev/null") == 2);
  CHECK(run(base + " builtin:heart --sizes 64,x 2> /dev/null") == 2);
  CHECK(run(base + " builtin:heart --repeat 0 2> /dev/null") == 2);
  CHECK(run(base + " builtin:heart --modes direct,direct 2> /dev/null") == 2);
  CHECK(run(base + " builtin:heart --sizes 64 --panel-size 128 2> /dev/null") == 2);
  CHECK(run(benchTool().string() + " builtin:heart 2> /dev/null") == 2);  // no --out
  CHECK(run(base + " /nonexistent/model.exfile --sizes 8 --modes reference 2> /dev/null") == 1);
  CHECK(run(benchTool().string() + " --help > /dev/null") == 0);
  // An output that cannot be written fails before any precompute or frame (even for root:
  // /proc accepts no new file), naming the path; the report folder itself is checked too.
  const std::string log = out + "_log.txt";
  CHECK(run(benchTool().string() + " --out " + out +
            " builtin:heart --sizes 8 --modes reference,proxy --cache /proc/xiray.h5 2> " + log) ==
        1);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CAPTURE(text);
  CHECK(text.find("/proc/xiray.h5") != std::string::npos);
  CHECK(text.find("precomputing") == std::string::npos);
  CHECK(run(benchTool().string() + " --quiet --out /proc/xiray_bench builtin:heart --sizes 8 "
            "--modes reference 2> /dev/null") == 1);
  fs::remove(log);
  fs::remove_all(out);
}

TEST_CASE("bench schedule: back to back by default, round-robin over the modes with "
          "--interleave", "[formats]") {
  using xiray::BenchFrame;
  using xiray::benchSchedule;
  // Three columns (reference, direct, proxy), sizes 64 and 128, one warm-up, two timed frames.
  const std::vector<int> sizes = {64, 128};
  const auto serial = benchSchedule(3, sizes, 1, 2, false, true);
  std::vector<BenchFrame> expected;
  for (size_t c = 0; c < 3; ++c)
    for (int s : sizes) {
      expected.push_back({c, s, false});
      expected.push_back({c, s, true});
      expected.push_back({c, s, true});
    }
  CHECK(serial == expected);

  // Interleaved: per size, the reference once, the warm-ups of direct and proxy, then
  // direct, proxy, direct, proxy.
  const auto interleaved = benchSchedule(3, sizes, 1, 2, true, true);
  expected.clear();
  for (int s : sizes) {
    expected.push_back({0, s, true});
    expected.push_back({1, s, false});
    expected.push_back({2, s, false});
    for (int f = 0; f < 2; ++f) {
      expected.push_back({1, s, true});
      expected.push_back({2, s, true});
    }
  }
  CHECK(interleaved == expected);

  // Two warm-ups, three timed frames, four columns, no reference: the warm-up rounds come
  // first, then the timed rounds (A B C D A B C D …); every cell has its frames.
  const auto noReference = benchSchedule(4, {256}, 2, 3, true, false);
  REQUIRE(noReference.size() == 4 * 5);
  for (size_t i = 0; i < noReference.size(); ++i) {
    CAPTURE(i);
    CHECK(noReference[i].column == i % 4);
    CHECK(noReference[i].size == 256);
    CHECK(noReference[i].timed == (i >= 8));
  }
  // Without warm-up frames the timed rounds start at once; a single column is back to back.
  CHECK(benchSchedule(2, {8}, 0, 2, true, false) ==
        std::vector<BenchFrame>{{0, 8, true}, {1, 8, true}, {0, 8, true}, {1, 8, true}});
  CHECK(benchSchedule(1, {8}, 1, 1, true, true) == std::vector<BenchFrame>{{0, 8, true}});
  CHECK(benchSchedule(0, sizes, 1, 1, true, true).empty());
}

TEST_CASE("xiray-bench --interleave: the reference renders once per size, every other cell "
          "its warm-up and timed frames", "[gpu]") {
  REQUIRE(fs::exists(benchTool()));
  const fs::path out = fs::temp_directory_path() / "xiray_bench_interleave_test";
  fs::remove_all(out);
  const std::string command = benchTool().string() +
                              " builtin:heart --field radial_strain --tf three-band --sizes 32,48 "
                              "--modes reference,direct,resample --resample-n 16 --warmup 1 "
                              "--repeat 2 --interleave --quiet --out " + out.string();
  CAPTURE(command);
  REQUIRE(run(command) == 0);
  auto jsonText = xiray::readFile(out / "results.json");
  REQUIRE(jsonText.ok());
  const nlohmann::json j = nlohmann::json::parse(*jsonText);
  CHECK(j["interleave"] == true);
  REQUIRE(j["cells"].size() == 6);
  // Listed column by column, size by size, whatever order they rendered in.
  const char* columns[] = {"reference", "reference", "direct", "direct", "resample16",
                           "resample16"};
  for (size_t i = 0; i < 6; ++i) {
    const nlohmann::json& c = j["cells"][i];
    CAPTURE(i, c.dump());
    CHECK(c["column"] == columns[i]);
    CHECK(c["width"] == (i % 2 ? 48 : 32));
    const bool reference = i < 2;
    CHECK(c["warmup"] == (reference ? 0 : 1));
    CHECK(c["wallSeconds"].size() == (reference ? 1u : 2u));
    CHECK(c.contains("error") == !reference);
    if (!reference) CHECK(c["error"]["pixels"] == (i % 2 ? 48 * 48 : 32 * 32));
  }
  auto report = xiray::readFile(out / "report.md");
  REQUIRE(report.ok());
  CHECK(report->find("interleaved") != std::string::npos);
  fs::remove_all(out);
}

TEST_CASE("bench plot: log axes, lines and legend land where the data says", "[formats]") {
  using namespace xiray;
  PlotOptions o;
  o.title = "T";
  o.x = {"X", AxisScale::Log, {10, 100, 1000}};
  o.y = {"Y", AxisScale::Log, {}};
  // One straight line on log-log axes from (10, 0.01) to (1000, 100).
  const PlotSeries s{"A", {10, 100, 1000}, {0.01, 1, 100}, -1};
  auto image = renderPlot({s}, o);
  REQUIRE(image.ok());
  REQUIRE(image->width() == 800);
  REQUIRE(image->height() == 560);
  // The series colour (the first palette entry) must appear across the plot.
  const Rgba colour{0.00f, 0.45f, 0.70f, 1.0f};
  int minX = 10000, maxX = -1;
  long count = 0;
  for (int y = 0; y < image->height(); ++y)
    for (int x = 0; x < image->width(); ++x)
      if (image->at(x, y) == colour) {
        minX = std::min(minX, x);
        maxX = std::max(maxX, x);
        ++count;
      }
  REQUIRE(count > 100);
  CAPTURE(minX, maxX, count);
  // The legend sample sits at the left; the data line spans most of the width.
  CHECK(maxX - minX > 500);

  // Unknown characters are drawn as '?', lower case as upper case.
  CHECK(fontHasGlyph('a'));
  CHECK(fontHasGlyph('Z'));
  CHECK(fontHasGlyph('7'));
  CHECK_FALSE(fontHasGlyph('~'));
  CHECK(textWidth("ABC", 2) == 3 * 12 - 2);
  CHECK(formatTickLabel(1000) == "1000");
  CHECK(formatTickLabel(1e-5) == "1e-05");
  CHECK(formatTickLabel(2.5) == "2.5");
  CHECK(formatTickLabel(0.01) == "0.01");
  CHECK(formatTickLabel(256) == "256");

  Image text(40, 20, {1, 1, 1, 1});
  drawText(text, 1, 1, "1", 1, {0, 0, 0, 1});
  // The glyph '1' has its stem in column 2: rows 0..6 of x = 3 are ink.
  for (int y = 1; y <= 7; ++y) CHECK(text.at(3, y) == Rgba{0, 0, 0, 1});
  CHECK(text.at(1, 1) == Rgba{1, 1, 1, 1});

  // Errors: no drawable point, mismatched lengths, tiny canvas.
  CHECK_FALSE(renderPlot({PlotSeries{"neg", {1, 2}, {-1, 0}, -1}}, o).ok());
  CHECK_FALSE(renderPlot({PlotSeries{"bad", {1, 2}, {1}, -1}}, o).ok());
  PlotOptions tiny = o;
  tiny.width = 100;
  CHECK_FALSE(renderPlot({s}, tiny).ok());
}
