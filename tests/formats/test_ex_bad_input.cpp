// EX reader on bad input: every case is an error naming the file and the line, never a crash.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <random>

#include "formats/ex_reader.h"

using namespace xiray;

namespace {

/// A valid EX Version 2 unit cube, one trilinear element.
std::string cubeText() {
  std::string t =
      "EX Version: 2\nRegion: /\n!#nodeset nodes\nShape. Dimension=0\n#Fields=1\n"
      "1) coordinates, coordinate, rectangular cartesian, real, #Components=3\n"
      " x. #Values=1 (value)\n y. #Values=1 (value)\n z. #Values=1 (value)\n";
  for (int i = 0; i < 8; ++i)
    t += "Node: " + std::to_string(i + 1) + "\n " + std::to_string(i & 1) + " " +
         std::to_string((i >> 1) & 1) + " " + std::to_string((i >> 2) & 1) + "\n";
  t += "!#mesh mesh3d, dimension=3, nodeset=nodes\nShape. Dimension=3, line*line*line\n"
       "#Scale factor sets=0\n#Nodes=8\n#Fields=1\n"
       "1) coordinates, coordinate, rectangular cartesian, real, #Components=3\n";
  for (const char* c : {"x", "y", "z"}) {
    t += std::string(" ") + c +
         ". l.Lagrange*l.Lagrange*l.Lagrange, no modify, standard node based.\n  #Nodes=8\n";
    for (int n = 1; n <= 8; ++n)
      t += "  " + std::to_string(n) + ". #Values=1\n   Value labels: value\n";
  }
  t += "Element: 1\n Nodes:\n 1 2 3 4 5 6 7 8\n";
  return t;
}

std::string replaced(std::string t, const std::string& from, const std::string& to) {
  const size_t p = t.find(from);
  REQUIRE(p != std::string::npos);
  return t.replace(p, from.size(), to);
}

/// 1-based number of the line holding `needle` (first occurrence).
int lineOf(const std::string& t, const std::string& needle) {
  const size_t p = t.find(needle);
  REQUIRE(p != std::string::npos);
  return 1 + static_cast<int>(std::count(t.begin(), t.begin() + static_cast<long>(p), '\n'));
}

std::filesystem::path writeTemp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "xiray_ex_bad_input";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

void expectError(const std::string& name, const std::string& text, int line,
                 const std::string& mustContain, const ExReadOptions& o = {}) {
  const auto file = writeTemp(name, text);
  const Result<Model> m = readExModel({file}, o);
  CAPTURE(name);
  REQUIRE_FALSE(m.ok());
  const std::string& e = m.error();
  CAPTURE(e);
  CHECK(e.find(file.string() + ":" + std::to_string(line) + ":") != std::string::npos);
  CHECK(e.find(mustContain) != std::string::npos);
}

}  // namespace

TEST_CASE("EX bad input: the valid cube reads", "[formats]") {
  const auto file = writeTemp("cube_ok.ex2", cubeText());
  const Result<Model> m = readExModel({file});
  REQUIRE(m.ok());
  CHECK(modelVolume(m.value()) == Approx(1.0).epsilon(1e-14));
}

TEST_CASE("EX nodes defined twice merge as in Zinc: the later field values win", "[formats]") {
  const std::string cube = cubeText();
  const std::string node8 = "Node: 8\n 1 1 1\n";
  // Node 8 again under the same header, at (2, 2, 2): the second definition replaces the first.
  const std::string twice = replaced(cube, node8, node8 + "Node: 8\n 2 2 2\n");
  const std::string moved = replaced(cube, node8, "Node: 8\n 2 2 2\n");
  const Result<Model> a = readExModel({writeTemp("node_twice.ex2", twice)});
  const Result<Model> b = readExModel({writeTemp("node_moved.ex2", moved)});
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a->nodeCount == 8);
  const double volume = modelVolume(b.value());
  CHECK(volume > 1.5);
  CHECK(modelVolume(a.value()) == Approx(volume).epsilon(1e-14));

  // Node 3 again under a header with another field only: its coordinates are kept.
  const std::string other =
      "Shape. Dimension=0\n#Fields=1\n"
      "1) temperature, field, rectangular cartesian, real, #Components=1\n"
      " temperature. #Values=1 (value)\nNode: 3\n 37\n";
  const std::string merged = replaced(cube, "!#mesh", other + "!#mesh");
  const Result<Model> c = readExModel({writeTemp("node_merged.ex2", merged)});
  if (!c) FAIL(c.error());
  CHECK(c->nodeCount == 8);
  CHECK(modelVolume(c.value()) == Approx(1.0).epsilon(1e-14));
}

TEST_CASE("EX data points, string and element_xi node fields are read past", "[formats]") {
  const std::string points =
      "!#nodeset datapoints\nDefine node template: datapoint1\nShape. Dimension=0\n#Fields=3\n"
      "1) coordinates, coordinate, rectangular cartesian, real, #Components=3\n"
      " x. #Values=1 (value)\n y. #Values=1 (value)\n z. #Values=1 (value)\n"
      "2) marker_name, field, string, #Components=1\n 1. #Values=1 (value)\n"
      "3) marker_location, field, element_xi, host mesh=mesh3d, host mesh dimension=3, "
      "#Components=1\n 1. #Values=1 (value)\n"
      "Node template: datapoint1\nNode: 1\n 5 5 5\n \"apex point\"\n 1 0.5 0.5 0.5\n"
      "Node: 2\n 6 6 6\n plain\n 1 0.25 0.25 0.25\n";
  const std::string t = replaced(cubeText(), "!#mesh", points + "!#mesh");
  const Result<Model> m = readExModel({writeTemp("datapoints.exf", t)});
  if (!m) FAIL(m.error());
  CHECK(m->nodeCount == 8);
  CHECK(m->fields.empty());
  // Data point 1 (at 5,5,5) must not replace mesh node 1.
  CHECK(modelVolume(m.value()) == Approx(1.0).epsilon(1e-14));
  CHECK(m->elements[0].worldFromXi({0, 0, 0}).norm() < 1e-15);
  // A string field on an element is not supported: an error naming the line.
  const std::string e = replaced(
      cubeText(),
      "#Fields=1\n1) coordinates, coordinate, rectangular cartesian, real, #Components=3\n x. l.",
      "#Fields=1\n1) coordinates, coordinate, rectangular cartesian, string, #Components=3\n x. "
      "l.");
  expectError("string_element_field.exf", e, lineOf(e, "cartesian, string"), "value type string");
}

TEST_CASE("EX bad input: truncated files", "[formats]") {
  const std::string t = cubeText();
  const std::string cut = t.substr(0, t.find("Node: 5\n") + 8);
  expectError("trunc_node.ex2", cut, lineOf(cut, "Node: 5"), "expected 3 values for node 5");
  const std::string cut2 = t.substr(0, t.find(" 1 2 3 4 5") + 6);
  expectError("trunc_element.ex2", cut2, lineOf(cut2, " 1 2 3"), "node identifiers of element 1");
  const std::string cut3 = t.substr(0, t.find("  5. #Values=1"));
  expectError("trunc_header.ex2", cut3, lineOf(cut3, "  4. #Values=1") + 1,
              "needs 8 parameter maps");
}

TEST_CASE("EX bad input: missing node, unknown basis, missing components", "[formats]") {
  const std::string t = cubeText();
  expectError("missing_node.ex2", replaced(t, " 1 2 3 4 5 6 7 8", " 1 2 3 4 5 6 7 99"),
              lineOf(t, "Element: 1"), "node 99");
  const std::string b =
      replaced(t, " x. l.Lagrange*l.Lagrange*l.Lagrange", " x. q.Bogus*l.Lagrange*l.Lagrange");
  expectError("unknown_basis.ex2", b, lineOf(b, "q.Bogus"),
              "unknown basis 'q.Bogus*l.Lagrange*l.Lagrange'");
  const std::string c = replaced(t, " z. #Values=1 (value)\n", "");
  expectError("few_components_node.ex2", c, lineOf(c, "Node: 1"), "declares 3 components");
  // The element header's z block removed: its field then runs into the element record.
  const size_t z = t.find(" z. l.Lagrange");
  std::string d = t;
  d.erase(z, t.find("Element: 1") - z);
  expectError("few_components_element.ex2", d, lineOf(d, "Element: 1"), "declares 3 components");
}

TEST_CASE("EX bad input: legacy value indices in EX Version 2", "[formats]") {
  const std::string t = cubeText();
  const std::string v = replaced(t, "   Value labels: value\n", "   Value indices: 1\n");
  expectError("v2_indices.ex2", v, lineOf(v, "Value indices: 1"), "not allowed in EX Version 2");
}

TEST_CASE("EX bad input: NaN and Inf values", "[formats]") {
  const std::string t = cubeText();
  const std::string n = replaced(t, "Node: 3\n 0 1 0", "Node: 3\n nan 1 0");
  expectError("nan.ex2", n, lineOf(n, " nan 1 0"), "finite number");
  const std::string i = replaced(t, "Node: 6\n 1 0 1", "Node: 6\n 1 -inf 1");
  expectError("inf.ex2", i, lineOf(i, " 1 -inf 1"), "finite number");
}

TEST_CASE("EX bad input: folded element (det J <= 0)", "[formats]") {
  const std::string t = replaced(cubeText(), "Node: 8\n 1 1 1", "Node: 8\n 0.05 0.05 0.05");
  expectError("folded.ex2", t, lineOf(t, "Element: 1"), "element 1 is inverted or folded");
  ExReadOptions allow;
  allow.allowInvertedElements = true;
  const Result<Model> m = readExModel({writeTemp("folded.ex2", t)}, allow);
  CHECK(m.ok());
  // A mirrored (left-handed) element: det J = -1 everywhere.
  const std::string mirrored = replaced(cubeText(), " 1 2 3 4 5 6 7 8", " 2 1 4 3 6 5 8 7");
  expectError("mirrored.ex2", mirrored, lineOf(mirrored, "Element: 1"), "minimum of -1");
  const Result<Model> mm = readExModel({writeTemp("mirrored.ex2", mirrored)}, allow);
  REQUIRE(mm.ok());
  CHECK(modelVolume(mm.value()) == Approx(1.0).epsilon(1e-14));
}

TEST_CASE("EX bad input: empty, binary and garbage files", "[formats]") {
  expectError("empty.exf", "", 1, "empty file");
  expectError("blank.exf", "\n   \n\n", 1, "empty file");
  std::string bin = "EX Version: 3\nRegion: /\n";
  bin += std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16);
  expectError("binary.exf", bin, 4, "binary data");
  expectError("garbage.exf", "EX Version: 3\nhello world\n", 2, "expected an EX keyword");
  expectError("version.exf", "EX Version: 9\n", 1, "EX Version: 1, 2 or 3");
  const auto none = std::filesystem::temp_directory_path() / "xiray_ex_bad_input" / "absent.exf";
  const Result<Model> m = readExModel({none});
  REQUIRE_FALSE(m.ok());
  CHECK(m.error().find("absent.exf") != std::string::npos);
}

TEST_CASE("EX bad input: truncated and corrupted real models never crash", "[formats]") {
  const auto dir = std::filesystem::path(XIRAY_TEST_DATA_DIR) / "ex";
  std::vector<std::filesystem::path> sources;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) sources.push_back(entry.path());
  std::sort(sources.begin(), sources.end());
  REQUIRE(sources.size() == 9);
  std::mt19937 rng(99);
  const std::string alphabet = "0123456789.-+eE ,=:()\n\tabcxyz#!*";
  int errors = 0, runs = 0;
  for (const auto& src : sources) {
    std::ifstream in(src, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    REQUIRE(text.size() > 100);
    std::uniform_int_distribution<size_t> pos(0, text.size() - 1);
    std::uniform_int_distribution<size_t> ch(0, alphabet.size() - 1);
    for (int trial = 0; trial < 24; ++trial) {
      std::string t = text;
      if (trial % 2 == 0) {
        t.resize(pos(rng));
      } else {
        for (int k = 0; k < 1 + trial / 4; ++k) t[pos(rng)] = alphabet[ch(rng)];
      }
      const auto file = writeTemp("fuzz_" + src.filename().string(), t);
      std::vector<std::filesystem::path> files{file};
      // The CAP element file needs its node file.
      if (src.extension() == ".exelem") files.push_back(dir / "cap_lv_16" / "heartmodel.exnode");
      const Result<Model> m = readExModel(files);
      ++runs;
      if (m.ok()) continue;
      ++errors;
      CAPTURE(src.filename().string(), trial, m.error());
      // Every error names a file and a line ("path:LINE:").
      const size_t at = m.error().find(".ex");
      REQUIRE(at != std::string::npos);
      const size_t colon = m.error().find(':', at);
      REQUIRE(colon != std::string::npos);
      CHECK(std::isdigit(static_cast<unsigned char>(m.error()[colon + 1])));
    }
  }
  std::printf("EX fuzz: %d corrupted inputs, %d rejected with file:line messages\n", runs, errors);
  CHECK(errors > runs / 2);
}
