// xiray-render end to end: the tool run as a subprocess on builtin:heart (XIRAY_BINARY_DIR).
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include "core/image.h"
#include "formats/image_io.h"

namespace {

std::filesystem::path renderTool() {
  return std::filesystem::path(XIRAY_BINARY_DIR) / "tools" / "xiray-render";
}

/// Exit status of `command` (a shell command line).
int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("xiray-render: direct and reference modes write a 32² PNG", "[gpu]") {
  REQUIRE(std::filesystem::exists(renderTool()));
  for (const std::string mode : {"reference", "direct"}) {
    const auto out = std::filesystem::temp_directory_path() / ("xiray_cli_" + mode + ".png");
    std::filesystem::remove(out);
    const std::string command = renderTool().string() + " builtin:heart --mode " + mode +
                                " --size 32x32 --json --out " + out.string() + " > /dev/null";
    CAPTURE(command);
    REQUIRE(run(command) == 0);
    REQUIRE(std::filesystem::exists(out));
    xiray::Result<xiray::Image> image = xiray::readImage(out);
    REQUIRE(image.ok());
    REQUIRE(image->width() == 32);
    REQUIRE(image->height() == 32);
    std::filesystem::remove(out);
  }
}

TEST_CASE("xiray-render: --edges draws the element boundaries over the volume", "[cli]") {
  // The reference of the heart at 64², with and without edges: the edge pixels take the edge
  // colour at its opacity, the others stay as they were.
  const auto dir = std::filesystem::temp_directory_path();
  const auto plain = dir / "xiray_cli_edges_plain.pfm", edged = dir / "xiray_cli_edges.pfm";
  const std::string base = renderTool().string() + " builtin:heart --size 64x64 --field " +
                           "radial_strain --tf three-band > /dev/null --float ";
  REQUIRE(run(base + plain.string()) == 0);
  REQUIRE(run(base + edged.string() + " --edges --edge-colour 1,0,1 --edge-opacity 1") == 0);
  xiray::Result<xiray::Image> a = xiray::readImage(plain), b = xiray::readImage(edged);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  long changed = 0, magenta = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const xiray::Rgba p = a->at(x, y), q = b->at(x, y);
      if (p == q) continue;
      ++changed;
      if (q.r == 1.0f && q.g == 0.0f && q.b == 1.0f) ++magenta;
    }
  CAPTURE(changed, magenta);
  CHECK(changed > 100);
  CHECK(magenta == changed);
  const std::string usage = renderTool().string() + " builtin:heart --size 8x8 --edges --out " +
                            (dir / "xiray_cli_x.png").string() + " 2> /dev/null";
  CHECK(run(usage + " --edge-opacity 1.5") == 2);
  CHECK(run(usage + " --edge-colour 1,0") == 2);
  std::filesystem::remove(plain);
  std::filesystem::remove(edged);
}

TEST_CASE("xiray-render: --surface colour-maps a field on a face set, with isolines", "[cli]") {
  // The reference of the heart at 48²: the endocardium (ξ3 = 1 here) coloured opaquely over
  // the volume wherever a ray meets it, and isolines at values inside the field's range on it
  // change a few pixels more; bad surface options are usage errors.
  const auto dir = std::filesystem::temp_directory_path();
  const auto plain = dir / "xiray_cli_surface_plain.pfm", mapped = dir / "xiray_cli_surface.pfm",
             lined = dir / "xiray_cli_surface_iso.pfm";
  const std::string base = renderTool().string() + " builtin:heart --size 48x48 --field " +
                           "radial_strain --tf cool-warm > /dev/null --float ";
  const std::string surface = " --surface circumferential_strain --surface-faces xi3=1";
  REQUIRE(run(base + plain.string()) == 0);
  REQUIRE(run(base + mapped.string() + surface) == 0);
  REQUIRE(run(base + lined.string() + surface + " --isolines=-0.2,-0.15") == 0);
  xiray::Result<xiray::Image> a = xiray::readImage(plain), b = xiray::readImage(mapped),
                              c = xiray::readImage(lined);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  REQUIRE(c.ok());
  const xiray::ImageDifference surfaceChange = xiray::compareImages(*a, *b, 0.02);
  const xiray::ImageDifference isolineChange = xiray::compareImages(*b, *c, 0.02);
  CAPTURE(surfaceChange.fractionAboveThreshold, isolineChange.fractionAboveThreshold);
  CHECK(surfaceChange.fractionAboveThreshold > 0.04);  // measured 0.08 (the heart covers ~0.2)
  CHECK(isolineChange.fractionAboveThreshold > 0.0);
  CHECK(isolineChange.fractionAboveThreshold < 0.1);
  const std::string usage = renderTool().string() + " builtin:heart --size 8x8 --out " +
                            (dir / "xiray_cli_x.png").string() + " 2> /dev/null";
  CHECK(run(usage + " --surface no_such_field") == 2);
  CHECK(run(usage + " --surface radial_strain --surface-faces xi4=0") == 2);
  CHECK(run(usage + " --surface radial_strain --isolines 0.1,x") == 2);
  CHECK(run(usage + " --surface radial_strain --surface-opacity 2") == 2);
  for (const auto& f : {plain, mapped, lined}) std::filesystem::remove(f);
}

TEST_CASE("xiray-render: usage errors exit 2, failures exit 1, double precision in direct",
          "[gpu]") {
  const std::string base = renderTool().string() + " builtin:heart --size 8x8 --out " +
                           (std::filesystem::temp_directory_path() / "xiray_cli_x.png").string();
  CHECK(run(base + " --mode proxy 2> /dev/null") == 2);           // no --cache
  CHECK(run(base + " --mode resample 2> /dev/null") == 2);        // no --grid / --resample
  CHECK(run(base + " --mode nonsense 2> /dev/null") == 2);
  CHECK(run(base + " --mode proxy --cache x.h5 --precision double 2> /dev/null") == 2);
  // lavapipe has shaderFloat64: direct renders in double (a device without it exits 1).
  const std::string json = (std::filesystem::temp_directory_path() / "xiray_cli_d.json").string();
  REQUIRE(run(base + " --mode direct --precision double --json > " + json) == 0);
  std::ifstream in(json);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CAPTURE(text);
  CHECK(text.find("\"precision\":\"double\"") != std::string::npos);
  CHECK(run(base + " --mode resample --grid /nonexistent.h5 2> /dev/null") == 1);
}

TEST_CASE("xiray-render: a cache from the default xiray-precompute renders the heart as direct does",
          "[gpu]") {
  // The path a user takes (issue #15): the default precompute options, then proxy mode. The
  // other proxy image tests build their tables at a tenth of the tolerance; this one renders
  // exactly what `xiray-precompute MODEL --out CACHE` writes.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "xiray_cli_default_cache";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path precomputeTool = fs::path(XIRAY_BINARY_DIR) / "tools" / "xiray-precompute";
  const fs::path cache = dir / "heart.h5";
  REQUIRE(run(precomputeTool.string() + " builtin:heart --quiet --out " + cache.string() +
              " > /dev/null") == 0);
  const std::string base = renderTool().string() +
                           " builtin:heart --field radial_strain --tf three-band --size 96x96 "
                           "--orbit 30,20,0";
  std::map<std::string, xiray::Image> images;
  for (const std::string mode : {"reference", "direct", "proxy"}) {
    const fs::path pfm = dir / (mode + ".pfm");
    const std::string cacheOption = mode == "proxy" ? " --cache " + cache.string() : "";
    REQUIRE(run(base + cacheOption + " --mode " + mode + " --float " + pfm.string() +
                " > /dev/null") == 0);
    auto image = xiray::readImage(pfm);
    REQUIRE(image.ok());
    images.emplace(mode, std::move(*image));
  }
  const auto proxy = xiray::compareImages(images.at("proxy"), images.at("reference"), 1.0 / 255);
  const auto direct = xiray::compareImages(images.at("direct"), images.at("reference"), 1.0 / 255);
  const auto twins = xiray::compareImages(images.at("proxy"), images.at("direct"), 1.0 / 255);
  CAPTURE(proxy.rmse, proxy.maxAbsError, direct.rmse, direct.maxAbsError, twins.rmse,
          twins.fractionAboveThreshold);
  // The proxy image is as close to the reference as direct's (silhouette pixels, where the
  // flat peel and the exact surface disagree, may cost both), and proxy and direct agree
  // nearly everywhere (measured at 96²: RMSE 7.2e-9 each against the reference, max 2.4e-7;
  // no silhouette pixel differs at this size).
  size_t coloured = 0;
  for (const xiray::Rgba& p : images.at("reference").pixels())
    coloured += std::max({p.r, p.g, p.b}) > 0.05f;
  CHECK(coloured > images.at("reference").pixels().size() / 20);
  CHECK(proxy.rmse <= 1.1 * direct.rmse + 1e-4);
  CHECK(twins.fractionAboveThreshold <= 0.002);
  fs::remove_all(dir);
}

TEST_CASE("xiray-render: --integration and --converged, and the float-range warning", "[gpu]") {
  const auto tmp = std::filesystem::temp_directory_path();
  const std::string base = renderTool().string() + " builtin:heart --size 16x16 --out " +
                           (tmp / "xiray_cli_i.png").string();
  CHECK(run(base + " --integration sampled > /dev/null") == 0);
  CHECK(run(base + " --integration exact 2> /dev/null") == 2);
  CHECK(run(base + " --mode direct --converged 2> /dev/null") == 2);  // reference only
  const std::string json = (tmp / "xiray_cli_c.json").string();
  REQUIRE(run(base + " --field radial_strain --tf three-band --converged --json > " + json) == 0);
  std::ifstream in(json);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CAPTURE(text);
  CHECK(text.find("\"convergedHalvings\":") != std::string::npos);
  CHECK(text.find("\"integration\":\"preintegrated\"") != std::string::npos);
  // The magnitude of a unit fibre vector spans 6.4e-7 of its value: the GPU modes say that
  // float cannot resolve it; a field with a real range gets no such warning.
  const std::string tongue = renderTool().string() + " builtin:tongue:1 --mode direct --size 8x8 "
                             "--out " + (tmp / "xiray_cli_t.png").string();
  const std::string err = (tmp / "xiray_cli_t.err").string();
  for (const auto& [field, warned] : std::map<std::string, bool>{
           {"fibre_vertical:magnitude", true}, {"fibre_longitudinal.z", false}}) {
    CAPTURE(field);
    REQUIRE(run(tongue + " --field " + field + " > /dev/null 2> " + err) == 0);
    std::ifstream e(err);
    const std::string stderrText((std::istreambuf_iterator<char>(e)),
                                 std::istreambuf_iterator<char>());
    CAPTURE(stderrText);
    CHECK((stderrText.find("finer than the GPU's float field values resolve") !=
           std::string::npos) == warned);
  }
}
