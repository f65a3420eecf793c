// xiray-render end to end: the tool run as a subprocess on builtin:heart (XIRAY_BINARY_DIR).
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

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
