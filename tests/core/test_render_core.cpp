// Camera, image, transfer function, rendering integral, and their files (PNG, PFM, JSON).
#include <limits>
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/camera.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/transfer_function.h"
#include "formats/atomic_file.h"
#include "formats/image_io.h"
#include "formats/json_io.h"

using namespace xiray;

namespace {

std::filesystem::path tempPath(const std::string& name) {
  const auto dir = std::filesystem::path(XIRAY_BINARY_DIR) / "test-output" / "render";
  std::filesystem::create_directories(dir);
  return dir / name;
}

}  // namespace

TEST_CASE("camera rays are unit length, centred and follow the field of view", "[core]") {
  Camera c;
  c.eye = {1.0, 2.0, 10.0};
  c.centre = {1.0, 2.0, 0.0};
  c.up = {0.0, 1.0, 0.0};
  c.fovYDegrees = 60.0;
  REQUIRE(c.valid());
  const int w = 40, h = 20;
  for (int y = 0; y < h; y += 3)
    for (int x = 0; x < w; x += 3) {
      const Ray r = c.ray(x, y, w, h);
      CAPTURE(x, y);
      REQUIRE(r.direction.norm() == Approx(1.0).margin(1e-14));
      REQUIRE((r.origin - c.eye).norm() == 0.0);
    }
  // The image centre looks at the centre; the top edge is fov/2 above it.
  const Ray centre = c.rayAt(w / 2.0, h / 2.0, w, h);
  REQUIRE((centre.direction - Eigen::Vector3d(0, 0, -1)).norm() < 1e-14);
  const Ray top = c.rayAt(w / 2.0, 0.0, w, h);
  REQUIRE(std::atan2(top.direction.y(), -top.direction.z()) == Approx(M_PI / 6).epsilon(1e-12));
  // x grows to the right (+x world here), y grows downwards.
  REQUIRE(c.ray(w - 1, h / 2, w, h).direction.x() > 0.0);
  REQUIRE(c.ray(w / 2, h - 1, w, h).direction.y() < 0.0);
  // Square pixels: the right edge is aspect × the top edge's tangent.
  const Ray right = c.rayAt(w, h / 2.0, w, h);
  REQUIRE(right.direction.x() / -right.direction.z() ==
          Approx(2.0 * std::tan(M_PI / 6)).epsilon(1e-12));
}

TEST_CASE("orthographic rays are parallel and span the view height", "[core]") {
  Camera c;
  c.eye = {0.0, 0.0, 5.0};
  c.centre = {0.0, 0.0, 0.0};
  c.up = {0.0, 1.0, 0.0};
  c.orthographic = true;
  c.viewHeight = 4.0;
  const Ray top = c.rayAt(8.0, 0.0, 16, 16);
  const Ray bottom = c.rayAt(8.0, 16.0, 16, 16);
  REQUIRE((top.direction - Eigen::Vector3d(0, 0, -1)).norm() < 1e-15);
  REQUIRE((bottom.direction - top.direction).norm() < 1e-15);
  REQUIRE(top.origin.y() - bottom.origin.y() == Approx(4.0).epsilon(1e-14));
  REQUIRE(top.origin.z() == 5.0);
}

TEST_CASE("orbit camera sits at azimuth/elevation/distance around the box centre", "[core]") {
  Box3 box;
  box.extend(Eigen::Vector3d(-1, -2, -3));
  box.extend(Eigen::Vector3d(3, 2, 1));
  OrbitParameters o;
  o.azimuthDegrees = 90.0;
  o.elevationDegrees = 0.0;
  o.distance = 10.0;
  Camera c = orbitCamera(box, o);
  REQUIRE((c.centre - Eigen::Vector3d(1, 0, -1)).norm() < 1e-15);
  REQUIRE((c.eye - Eigen::Vector3d(1, 10, -1)).norm() < 1e-12);
  o.azimuthDegrees = 0.0;
  o.elevationDegrees = 90.0;
  c = orbitCamera(box, o);
  REQUIRE((c.eye - Eigen::Vector3d(1, 0, 9)).norm() < 1e-12);
  REQUIRE(c.valid());  // looking straight down `up` picks another up
  o.distance = 0.0;    // fit: the bounding sphere fills the field of view with 5 % margin
  o.elevationDegrees = 30.0;
  c = orbitCamera(box, o, 40.0);
  const double radius = 0.5 * box.diagonal();
  REQUIRE((c.eye - c.centre).norm() == Approx(1.05 * radius / std::sin(M_PI / 9)).epsilon(1e-12));
}

TEST_CASE("camera JSON round trip and rejection of bad files", "[core][formats]") {
  Camera c;
  c.eye = {0.1, -2.5, 7.25};
  c.centre = {1.0 / 3.0, 0.2, -0.7};
  c.up = {0.0, 0.0, 1.0};
  c.fovYDegrees = 37.5;
  c.orthographic = true;
  c.viewHeight = 3.125;
  const auto path = tempPath("camera.json");
  REQUIRE(writeCamera(path, c).ok());
  auto back = readCamera(path);
  REQUIRE(back.ok());
  REQUIRE(*back == c);  // doubles round-trip exactly

  auto wrongVersion = cameraFromJson(
      R"({"format":"xiray.camera","version":2,"eye":[0,0,1],"centre":[0,0,0],"up":[0,1,0]})",
      "cam.json");
  REQUIRE(!wrongVersion.ok());
  CAPTURE(wrongVersion.error());
  REQUIRE(wrongVersion.error().find("expected version 1, found 2") != std::string::npos);
  auto missing = cameraFromJson(R"({"format":"xiray.camera","version":1,"eye":[0,0,1]})", "c");
  REQUIRE(!missing.ok());
  REQUIRE(missing.error().find("\"centre\"") != std::string::npos);
  auto syntax = cameraFromJson("{\n\"format\": \"xiray.camera\",\n  \"version\": 1,,\n}", "s.json");
  REQUIRE(!syntax.ok());
  CAPTURE(syntax.error());
  REQUIRE(syntax.error().rfind("s.json:3:", 0) == 0);
  auto degenerate = cameraFromJson(
      R"({"format":"xiray.camera","version":1,"eye":[0,0,0],"centre":[0,0,0],"up":[0,1,0]})", "d");
  REQUIRE(!degenerate.ok());
}

TEST_CASE("transfer function lookup is piecewise linear with steps and clamped ends", "[core]") {
  TransferFunction tf;
  tf.name = "t";
  tf.points = {{0.0, 0.0, 0.0, 0.0, 0.0},
               {1.0, 1.0, 0.5, 0.0, 0.2},
               {1.0, 0.0, 0.0, 1.0, 0.8},
               {3.0, 0.0, 1.0, 1.0, 0.4}};
  REQUIRE(tf.validate().ok());
  REQUIRE((tf.lookup(-5.0) - Eigen::Vector4d(0, 0, 0, 0)).norm() == 0.0);
  REQUIRE((tf.lookup(0.5) - Eigen::Vector4d(0.5, 0.25, 0.0, 0.1)).norm() < 1e-15);
  // At a step the right-hand value holds; just below it, the left ramp.
  REQUIRE((tf.lookup(1.0) - Eigen::Vector4d(0.0, 0.0, 1.0, 0.8)).norm() < 1e-15);
  REQUIRE((tf.lookup(std::nextafter(1.0, 0.0)) - Eigen::Vector4d(1.0, 0.5, 0.0, 0.2)).norm() < 1e-12);
  REQUIRE((tf.lookup(2.0) - Eigen::Vector4d(0.0, 0.5, 1.0, 0.6)).norm() < 1e-15);
  REQUIRE((tf.lookup(9.0) - Eigen::Vector4d(0.0, 1.0, 1.0, 0.4)).norm() == 0.0);
  REQUIRE(tf.lookup(std::nan("")).norm() == 0.0);

  const TransferFunction r = tf.rescaledTo(-1.0, 5.0);
  REQUIRE(r.points[1].x == Approx(1.0).epsilon(1e-15));
  REQUIRE(r.points[3].x == 5.0);
  REQUIRE((r.lookup(3.0) - tf.lookup(2.0)).norm() < 1e-15);
  // A constant field's range: the function centred on the value, its middle there, and values
  // a rounding away from it get nearly the same colour.
  const TransferFunction c = tf.rescaledTo(1.0, 1.0);
  REQUIRE(c.domainLo() == Approx(1.0 - 1e-3).epsilon(1e-12));
  REQUIRE(c.domainHi() == Approx(1.0 + 1e-3).epsilon(1e-12));
  REQUIRE((c.lookup(1.0) - tf.lookup(0.5 * (tf.domainLo() + tf.domainHi()))).norm() < 1e-12);
  REQUIRE((c.lookup(1.0 - 1e-7) - c.lookup(1.0)).norm() < 1e-3);

  TransferFunction bad = tf;
  bad.points[2].x = 0.5;
  REQUIRE(!bad.validate().ok());
  bad = tf;
  bad.points[1].a = 1.5;
  REQUIRE(!bad.validate().ok());
}

TEST_CASE("three-band preset is opaque exactly in the seed's bands", "[core]") {
  const TransferFunction tf = threeBandPreset();
  REQUIRE(tf.validate().ok());
  REQUIRE(!tf.rescale);
  struct Probe { double v; int channel; bool visible; };
  const Probe probes[] = {{-0.2, 0, false},  {-0.184, 0, true}, {-0.15, 0, true},
                          {-0.1301, 0, true}, {-0.13, 0, false}, {0.0, 1, false},
                          {0.03, 1, true},    {0.05, 1, false},  {0.25, 2, true},
                          {0.27, 2, false},   {0.1, 0, false}};
  for (const auto& p : probes) {
    CAPTURE(p.v);
    const Eigen::Vector4d c = tf.lookup(p.v);
    REQUIRE((c[3] > 0.0) == p.visible);
    if (p.visible) REQUIRE(c[p.channel] == 1.0);
  }
  for (const auto& name : transferFunctionPresetNames()) {
    auto preset = transferFunctionPreset(name);
    REQUIRE(preset.ok());
    REQUIRE(preset->validate().ok());
  }
  REQUIRE(!transferFunctionPreset("nope").ok());
}

TEST_CASE("three-band-context preset: the bands over a faint grey layer", "[core]") {
  const TransferFunction bands = threeBandPreset();
  const TransferFunction tf = threeBandContextPreset();
  REQUIRE(tf.validate().ok());
  REQUIRE(!tf.rescale);
  // Inside a band: the band exactly; outside: grey at the context opacity, up to ±1.
  for (double v : {-0.15, 0.03, 0.25}) {
    CAPTURE(v);
    REQUIRE(tf.lookup(v) == bands.lookup(v));
  }
  for (double v : {-0.99, -0.5, -0.2, 0.0, 0.1, 0.27, 0.99}) {
    CAPTURE(v);
    const Eigen::Vector4d c = tf.lookup(v);
    CHECK(c[3] == Approx(kContextOpacity).epsilon(1e-12));
    CHECK(c[0] == Approx(c[1]).epsilon(1e-12));
    CHECK(c[1] == Approx(c[2]).epsilon(1e-12));
    CHECK(c[0] > 0.5);
    CHECK(bands.lookup(v)[3] == 0.0);
  }
}

TEST_CASE("transfer function JSON round trip and rejection", "[core][formats]") {
  TransferFunction tf = threeBandPreset();
  tf.referenceStep = 0.123456789;
  const auto path = tempPath("tf.json");
  REQUIRE(writeTransferFunction(path, tf).ok());
  auto back = readTransferFunction(path);
  REQUIRE(back.ok());
  REQUIRE(*back == tf);
  TransferFunction cw = coolWarmPreset();
  auto cwBack = transferFunctionFromJson(transferFunctionToJson(cw), "cw");
  REQUIRE(cwBack.ok());
  REQUIRE(*cwBack == cw);

  auto unsorted = transferFunctionFromJson(
      R"({"format":"xiray.transfer-function","version":1,"points":[[1,0,0,0,0],[0,1,1,1,1]]})",
      "u.json");
  REQUIRE(!unsorted.ok());
  CAPTURE(unsorted.error());
  REQUIRE(unsorted.error().find("point 1") != std::string::npos);
  auto shortPoint = transferFunctionFromJson(
      R"({"format":"xiray.transfer-function","version":1,"points":[[1,0,0,0]]})", "p.json");
  REQUIRE(!shortPoint.ok());
  REQUIRE(shortPoint.error().find("point 0") != std::string::npos);
  auto wrongFormat = transferFunctionFromJson(R"({"format":"xiray.camera","version":1})", "f");
  REQUIRE(!wrongFormat.ok());
  REQUIRE(wrongFormat.error().find("xiray.transfer-function") != std::string::npos);
}

TEST_CASE("ParaView preset import merges colour and opacity points", "[core][formats]") {
  const std::string text = R"([
    {"Name": "first", "ColorSpace": "Diverging",
     "RGBPoints": [-1.0, 0.0, 0.0, 1.0,  0.0, 1.0, 1.0, 1.0,  1.0, 1.0, 0.0, 0.0],
     "Points": [-1.0, 0.0, 0.5, 0.0,  0.5, 0.5, 0.5, 0.0,  1.0, 1.0, 0.5, 0.0]},
    {"Name": "second", "RGBPoints": [0, 0, 0, 0,  10, 1, 1, 1]}
  ])";
  auto presets = paraViewPresetsFromJson(text, "pv.json");
  REQUIRE(presets.ok());
  REQUIRE(presets->size() == 2);
  const TransferFunction& a = (*presets)[0];
  REQUIRE(a.name == "first");
  REQUIRE(a.rescale);
  REQUIRE(a.points.size() == 4);  // x = -1, 0, 0.5, 1
  REQUIRE((a.lookup(-0.5) - Eigen::Vector4d(0.5, 0.5, 1.0, 1.0 / 6.0)).norm() < 1e-15);
  REQUIRE((a.lookup(0.5) - Eigen::Vector4d(1.0, 0.5, 0.5, 0.5)).norm() < 1e-15);
  REQUIRE((a.lookup(0.75) - Eigen::Vector4d(1.0, 0.25, 0.25, 0.75)).norm() < 1e-15);
  // Without "Points": ParaView's default ramp 0 → 1.
  const TransferFunction& b = (*presets)[1];
  REQUIRE((b.lookup(2.5) - Eigen::Vector4d(0.25, 0.25, 0.25, 0.25)).norm() < 1e-15);

  // Through a file, picked by name; then our own JSON of it reads back equal.
  const auto path = tempPath("paraview.json");
  REQUIRE(writeFileAtomically(path, text).ok());
  auto picked = readTransferFunction(path, "second");
  REQUIRE(picked.ok());
  REQUIRE(*picked == b);
  auto missing = readTransferFunction(path, "third");
  REQUIRE(!missing.ok());
  REQUIRE(missing.error().find("'first', 'second'") != std::string::npos);
  auto own = transferFunctionFromJson(transferFunctionToJson(a), "own");
  REQUIRE(own.ok());
  REQUIRE(*own == a);

  auto bad = paraViewPresetsFromJson(R"([{"Name": "x", "RGBPoints": [0, 1, 1]}])", "bad.json");
  REQUIRE(!bad.ok());
  REQUIRE(bad.error().find("multiple of 4") != std::string::npos);
}

TEST_CASE("sample indices: s_k = k·Δ in the half-open segment [sIn, sOut)", "[core]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 50.0), st(0.01, 1.3);
  for (int trial = 0; trial < 2000; ++trial) {
    const double step = st(rng), sIn = u(rng);
    const int64_t k = firstSampleIndex(sIn, step);
    CAPTURE(step, sIn, k);
    REQUIRE(k >= 0);
    REQUIRE(samplePosition(k, step) >= sIn);
    if (k > 0) REQUIRE(samplePosition(k - 1, step) < sIn);
  }
  // A sample exactly on a shared boundary belongs to the segment that starts there.
  REQUIRE(firstSampleIndex(3.0 * 0.5, 0.5) == 3);
  REQUIRE(firstSampleIndex(-2.0, 0.5) == 0);
}

TEST_CASE("compositing matches the closed-form sum for constant opacity and linear colour",
          "[core]") {
  // Colour c_k = c0 + k·c1 (a linear field through a linear TF), constant α per Δref.
  const double alpha = 0.03, ratio = 0.7;
  const double a1 = 1.0 - std::pow(1.0 - alpha, ratio), q = 1.0 - a1;
  const Eigen::Vector3d c0(0.1, 0.5, 0.9), c1(0.004, -0.002, -0.003);
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  const int n = 150;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d c = c0 + k * c1;
    compositeSample(acc, {c[0], c[1], c[2], alpha}, ratio);
    REQUIRE(!rayTerminated(acc));
  }
  const double geometric = (1.0 - std::pow(q, n)) / (1.0 - q);
  const double arithmetic =
      q * (1.0 - n * std::pow(q, n - 1) + (n - 1) * std::pow(q, n)) / ((1.0 - q) * (1.0 - q));
  for (int c = 0; c < 3; ++c) {
    CAPTURE(c);
    REQUIRE(acc[c] == Approx(a1 * (c0[c] * geometric + c1[c] * arithmetic)).margin(1e-14));
  }
  REQUIRE(acc[3] == Approx(1.0 - std::pow(q, n)).margin(1e-14));
  const Eigen::Vector4d pixel = finishRay(acc, {0.2, 0.3, 0.4});
  REQUIRE(pixel[0] == Approx(acc[0] + std::pow(q, n) * 0.2).margin(1e-14));
  REQUIRE(pixel[3] == acc[3]);
  // Opacity correction: two half steps equal one full step.
  Eigen::Vector4d half = Eigen::Vector4d::Zero(), full = Eigen::Vector4d::Zero();
  compositeSample(half, {1, 1, 1, 0.4}, 0.5);
  compositeSample(half, {1, 1, 1, 0.4}, 0.5);
  compositeSample(full, {1, 1, 1, 0.4}, 1.0);
  REQUIRE(half[3] == Approx(full[3]).margin(1e-15));
  REQUIRE(half[3] == Approx(0.4).margin(1e-15));
}

TEST_CASE("early termination threshold and resolved steps", "[core]") {
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  int samples = 0;
  while (!rayTerminated(acc)) {
    compositeSample(acc, {1, 0, 0, 0.5}, 1.0);
    ++samples;
  }
  REQUIRE(samples == 8);  // 1 − 0.5^7 < 0.995 <= 1 − 0.5^8
  Box3 box;
  box.extend(Eigen::Vector3d(0, 0, 0));
  box.extend(Eigen::Vector3d(3, 4, 12));
  TransferFunction tf = threeBandPreset();
  auto s = resolveSteps(box, {}, tf);
  REQUIRE(s.ok());
  REQUIRE(s->step == 13.0 / 512.0);
  REQUIRE(s->stepRatio == 1.0);
  tf.referenceStep = 0.1;
  s = resolveSteps(box, {.step = 0.05, .referenceStep = 0.7}, tf);
  REQUIRE(s.ok());
  REQUIRE(s->stepRatio == Approx(0.5).epsilon(1e-15));
  REQUIRE(!resolveSteps(box, {.step = -1.0}, tf).ok());
  REQUIRE(!resolveSteps(box, {.step = 1e-9}, tf).ok());
  REQUIRE(!resolveSteps(Box3{}, {}, tf).ok());
}

TEST_CASE("image comparison metrics on known images", "[core]") {
  Image a(4, 2, {0.5f, 0.5f, 0.5f, 1.0f}), b = a;
  auto same = compareImages(a, b, 0.01);
  REQUIRE(same.rmse == 0.0);
  REQUIRE(std::isinf(same.psnr));
  REQUIRE(same.fractionAboveThreshold == 0.0);
  // One pixel's red channel off by 0.25, another's blue by 0.005.
  b.at(1, 0).r = 0.75f;
  b.at(3, 1).b = 0.505f;
  auto d = compareImages(a, b, 0.01);
  const double rmse = std::sqrt((0.25 * 0.25 + 0.005 * 0.005) / 24.0);
  REQUIRE(d.rmse == Approx(rmse).epsilon(1e-6));
  REQUIRE(d.psnr == Approx(20.0 * std::log10(1.0 / rmse)).epsilon(1e-6));
  REQUIRE(d.maxAbsError == Approx(0.25).epsilon(1e-6));
  REQUIRE(d.fractionAboveThreshold == 1.0 / 8.0);
  REQUIRE(compareImages(a, b, 0.001).fractionAboveThreshold == 2.0 / 8.0);
  // Alpha is ignored unless asked for.
  b.at(0, 0).a = 0.0f;
  REQUIRE(compareImages(a, b, 0.01).maxAbsError == Approx(0.25).epsilon(1e-6));
  REQUIRE(compareImages(a, b, 0.01, true).maxAbsError == 1.0);
  const Image heat = differenceHeatmap(a, b, 0.25);
  REQUIRE(heat.at(0, 0) == heatColour(0.0));
  REQUIRE(heat.at(1, 0) == heatColour(1.0));
  REQUIRE(heatColour(1.0) == Rgba{1, 1, 1, 1});
  REQUIRE(heatColour(0.2) == Rgba{0, 0, 1, 1});
  // A NaN pixel is the largest error (it crashed the benchmark's heatmaps once).
  REQUIRE(heatColour(std::numeric_limits<double>::quiet_NaN()) == Rgba{1, 1, 1, 1});
}

TEST_CASE("PNG and PFM write → read round trips, and rejection of bad files", "[core][formats]") {
  Image img(7, 5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (auto& p : img.pixels()) p = {u(rng), u(rng), u(rng), u(rng)};
  img.at(0, 0) = {-0.5f, 1.5f, 0.0f, 1.0f};  // clamped in PNG, kept in PFM
  const auto png = tempPath("roundtrip.png");
  REQUIRE(writeImage(png, img).ok());
  auto back = readImage(png);
  REQUIRE(back.ok());
  REQUIRE(back->width() == 7);
  REQUIRE(back->height() == 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x)
      for (int c = 0; c < 4; ++c) {
        CAPTURE(x, y, c);
        const float expected = std::clamp(img.channel(x, y, c), 0.0f, 1.0f);
        REQUIRE(std::abs(back->channel(x, y, c) - expected) <= 0.5f / 255.0f + 1e-6f);
      }
  const auto pfm = tempPath("roundtrip.pfm");
  REQUIRE(writeImage(pfm, img).ok());
  auto fback = readImage(pfm);
  REQUIRE(fback.ok());
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x)
      for (int c = 0; c < 3; ++c) REQUIRE(fback->channel(x, y, c) == img.channel(x, y, c));
  REQUIRE(fback->at(3, 3).a == 1.0f);

  // Truncated PFM, wrong magic, not a PNG, unknown extension.
  auto bytes = readFile(pfm);
  REQUIRE(bytes.ok());
  const auto truncated = tempPath("truncated.pfm");
  REQUIRE(writeFileAtomically(truncated, bytes->substr(0, bytes->size() - 5)).ok());
  auto t = readPfm(truncated);
  REQUIRE(!t.ok());
  CAPTURE(t.error());
  REQUIRE(t.error().find("expected 420 bytes") != std::string::npos);
  const auto garbage = tempPath("garbage.png");
  REQUIRE(writeFileAtomically(garbage, "P6\n1 1\n255\nabc").ok());
  REQUIRE(!readPng(garbage).ok());
  REQUIRE(!readPfm(garbage).ok());
  REQUIRE(!readImage(tempPath("x.bmp")).ok());
  REQUIRE(!readImage(tempPath("does-not-exist.png")).ok());
}
