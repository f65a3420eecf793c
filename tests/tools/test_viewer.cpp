// xiray-view: the orbit control and the script parser, and the viewer end to end under Xvfb
// on lavapipe (XIRAY_BINARY_DIR): a script orbits, takes a screenshot and saves the camera,
// and xiray-render at that camera and size must give the same image.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <Eigen/Geometry>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/image.h"
#include "formats/image_io.h"
#include "formats/json_io.h"
#include "formats/model_io.h"
#include "runtime/vulkan_context.h"
#include "tools/xiray_view/viewer_orbit.h"
#include "tools/xiray_view/viewer_script.h"

namespace {

using namespace xiray;

std::filesystem::path tool(const std::string& name) {
  return std::filesystem::path(XIRAY_BINARY_DIR) / "tools" / name;
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "xiray_viewer_test";
  std::filesystem::create_directories(dir);
  return dir / name;
}

double cameraDistance(const Camera& a, const Camera& b) {
  return (a.eye - b.eye).norm() + (a.centre - b.centre).norm() + (a.up - b.up).norm() +
         std::abs(a.fovYDegrees - b.fovYDegrees);
}

Box3 heartBounds() {
  auto model = loadModel("builtin:heart");
  REQUIRE(model.ok());
  return model->bounds();
}

const char* kXvfb = "xvfb-run -a -s \"-screen 0 1280x1024x24\" ";

}  // namespace

TEST_CASE("viewer orbit: the orbit state is orbitCamera's, pan and zoom move it, reset returns",
          "[runtime]") {
  Box3 box;
  box.extend(Eigen::Vector3d(-1.0, -2.0, 0.5));
  box.extend(Eigen::Vector3d(3.0, 1.0, 2.0));
  const OrbitParameters start{30.0, 20.0, 0.0, {0.0, 0.0, 1.0}};
  OrbitController orbit(box, start, 35.0);
  const Camera initial = orbitCamera(box, start, 35.0);
  CHECK(orbit.camera() == initial);
  const double fitted = (initial.eye - initial.centre).norm();

  orbit.orbit(40.0, 10.0);
  const Camera turned = orbitCamera(box, {70.0, 30.0, fitted, {0.0, 0.0, 1.0}}, 35.0);
  CAPTURE(orbit.camera().eye.transpose(), turned.eye.transpose());
  CHECK(cameraDistance(orbit.camera(), turned) < 1e-12 * fitted);

  orbit.orbit(0.0, 120.0);  // elevation clamps at 89°
  CHECK(orbit.elevationDegrees() == Approx(89.0));
  CHECK(orbit.camera().valid());

  orbit.zoom(0.5);
  CHECK(orbit.distance() == Approx(0.5 * fitted).epsilon(1e-12));
  const Camera beforePan = orbit.camera();
  orbit.pan(100.0, 0.0, 200);  // half the view height to the right: the target moves left
  const Camera panned = orbit.camera();
  const Eigen::Vector3d right = beforePan.forward().cross(beforePan.up).normalized();
  const double viewHeight = 2.0 * 0.5 * fitted * std::tan(0.5 * 35.0 * 3.14159265358979 / 180.0);
  CHECK((panned.centre - beforePan.centre).dot(right) == Approx(-0.5 * viewHeight).epsilon(1e-9));
  CHECK((panned.eye - panned.centre - (beforePan.eye - beforePan.centre)).norm() < 1e-12 * fitted);

  orbit.reset();
  CHECK(orbit.camera() == initial);

  // A loaded camera is shown exactly; the orbit continues from it.
  const Camera loaded = orbitCamera(box, {-100.0, -15.0, 9.0, {0.0, 0.0, 1.0}}, 20.0);
  orbit.setCamera(loaded);
  CHECK(orbit.camera() == loaded);
  CHECK(orbit.azimuthDegrees() == Approx(-100.0));
  CHECK(orbit.elevationDegrees() == Approx(-15.0));
  orbit.orbit(0.0, 0.0);
  CHECK(cameraDistance(orbit.camera(), loaded) < 1e-12 * 9.0);
}

TEST_CASE("viewer script: actions parse; bad lines are rejected with file and line", "[runtime]") {
  auto ok = parseScript(
      "# demo\n0 orbit 40 -10\n\n0.5 zoom 0.8   # closer\n1 mode proxy\n"
      "1 spin 30 2\n1 spin 5 1 full\n2 screenshot out.png\n3 quit\n",
      "demo.txt");
  REQUIRE(ok.ok());
  REQUIRE(ok->size() == 7);
  CHECK((*ok)[0].verb == ScriptVerb::Orbit);
  CHECK((*ok)[0].numbers == std::vector<double>{40.0, -10.0});
  CHECK((*ok)[0].line == 2);
  CHECK((*ok)[1].time == 0.5);
  CHECK((*ok)[1].numbers == std::vector<double>{0.8});
  CHECK((*ok)[2].text == "proxy");
  CHECK((*ok)[3].text == "interactive");
  CHECK((*ok)[4].text == "full");
  CHECK((*ok)[5].text == "out.png");
  CHECK((*ok)[6].verb == ScriptVerb::Quit);

  const std::pair<const char*, const char*> bad[] = {
      {"0 orbit 1 2\n1 wobble\n", "s.txt:2: unknown action 'wobble'"},
      {"1 quit\n0.5 quit\n", "s.txt:2: expected a time >= 1"},
      {"x orbit 1 2\n", "s.txt:1: expected a time"},
      {"0 orbit 1\n", "s.txt:1: expected 'orbit DAZ DEL', found 1 argument(s)"},
      {"0 zoom 0\n", "s.txt:1: zoom: expected a factor > 0"},
      {"0 orbit 1 abc\n", "s.txt:1: 'orbit DAZ DEL': expected a number, found 'abc'"},
      {"0 lookup linear\n", "s.txt:1: lookup: expected blend or nearest"},
      {"0 spin 0 1\n", "s.txt:1: spin: expected 1..100000 frames"},
      {"0 edges maybe\n", "s.txt:1: edges: expected on or off"},
      {"0 surface-faces xi9=0\n", "s.txt:1: surface-faces: expected exterior"},
      {"0 isolines 0.1,x\n", "s.txt:1: isolines: expected values"},
      {"0\n", "s.txt:1: expected an action"},
  };
  for (const auto& [text, message] : bad) {
    auto r = parseScript(text, "s.txt");
    CAPTURE(text);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find(message) == 0);
  }
  CHECK_FALSE(readScript("/nonexistent/script.txt").ok());
}

TEST_CASE("xiray-view: usage errors exit 2, no display or a bad script exits 1", "[gpu]") {
  const std::string view = tool("xiray-view").string();
  REQUIRE(std::filesystem::exists(view));
  CHECK(run(view + " > /dev/null 2>&1") == 2);  // no MODEL
  CHECK(run(view + " builtin:heart --size 3x3 2> /dev/null") == 2);
  CHECK(run(view + " builtin:heart --mode proxy 2> /dev/null") == 2);  // no --cache
  CHECK(run(view + " builtin:heart --integration exact 2> /dev/null") == 2);
  CHECK(run(view + " --help > /dev/null") == 0);
  CHECK(run(view + " builtin:heart --script /nonexistent.txt 2> /dev/null") == 1);
  CHECK(run("env -u DISPLAY -u WAYLAND_DISPLAY " + view + " builtin:heart 2> /dev/null") == 1);
  CHECK(run(std::string(kXvfb) + view + " builtin:heart --size 64x48 --field no_such_field " +
            "2> /dev/null") == 2);
  const auto script = scratch("bad_action.txt");
  std::ofstream(script) << "0 mode proxy\n0 quit\n";  // proxy without --cache
  CHECK(run(std::string(kXvfb) + view + " builtin:heart --size 64x48 --script " + script.string() +
            " 2> /dev/null") == 1);
}

TEST_CASE(
    "xiray-view under Xvfb: the screenshot after orbiting equals xiray-render at the "
    "saved camera",
    "[gpu]") {
  // Direct mode and the reference mode (background rows with progress) on lavapipe. Both
  // tools run the same renderer on the same device, so the threshold is one 8-bit level
  // (1/255) per channel on every pixel: anything more is a different camera, size, transfer
  // function or field.
  const std::string view = tool("xiray-view").string();
  const std::string render = tool("xiray-render").string();
  REQUIRE(std::filesystem::exists(view));
  REQUIRE(std::filesystem::exists(render));
  const Box3 bounds = heartBounds();
  for (const std::string mode : {"direct", "reference"}) {
    const std::string size = mode == "direct" ? "64x48" : "32x24";
    const auto shot = scratch(mode + "_view.png"), camera = scratch(mode + "_camera.json"),
               ref = scratch(mode + "_render.png"), script = scratch(mode + "_script.txt");
    for (const auto& f : {shot, camera, ref}) std::filesystem::remove(f);
    std::ofstream(script) << "0 orbit 40 10\n0 screenshot " << shot.string() << "\n0 save-camera "
                          << camera.string() << "\n0.2 quit\n";
    const std::string command = std::string(kXvfb) + view + " builtin:heart --mode " + mode +
                                " --tf viridis --size " + size + " --script " + script.string();
    CAPTURE(command);
    REQUIRE(run(command) == 0);
    REQUIRE(std::filesystem::exists(shot));

    // The orbit happened: the saved camera is the orbit camera at (30 + 40, 20 + 10).
    auto saved = readCamera(camera);
    REQUIRE(saved.ok());
    const Camera expected = orbitCamera(bounds, {70.0, 30.0, 0.0, {0.0, 0.0, 1.0}});
    CAPTURE(saved->eye.transpose(), expected.eye.transpose());
    CHECK(cameraDistance(*saved, expected) < 1e-9 * bounds.diagonal());

    const std::string base = render + " builtin:heart --mode " + mode + " --tf viridis --size " +
                             size + " --json > /dev/null";
    REQUIRE(run(base + " --camera " + camera.string() + " --out " + ref.string()) == 0);
    auto a = readImage(shot), b = readImage(ref);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    REQUIRE(a->width() == b->width());
    REQUIRE(a->height() == b->height());
    const ImageDifference same = compareImages(*a, *b, 1.0 / 255.0 + 1e-6);
    CAPTURE(mode, same.rmse, same.maxAbsError, same.fractionAboveThreshold);
    CHECK(same.maxAbsError <= 1.0 / 255.0 + 1e-6);
    // Not trivially equal: the heart covers a good part of the (black) picture.
    const ImageDifference content = compareImages(*a, Image(a->width(), a->height()), 1.0 / 255.0);
    CAPTURE(content.fractionAboveThreshold);
    CHECK(content.fractionAboveThreshold > 0.1);  // measured: 0.196 (direct), 0.199 (reference)
  }
}

TEST_CASE("xiray-view under Xvfb: after an interactive spin, the proxy frame is xiray-render's",
          "[gpu]") {
  // The done-when of the viewer issue at a small size: a spin at the moving (adapted) scale,
  // then the refined full-size frame in proxy mode, equal to xiray-render --mode proxy with
  // the same cache at the saved camera within 1/255 RMSE (and every pixel within 1/255).
  const std::string view = tool("xiray-view").string();
  const std::string render = tool("xiray-render").string();
  const std::string precompute = tool("xiray-precompute").string();
  const auto cache = scratch("spin_heart.h5"), shot = scratch("spin_view.png"),
             camera = scratch("spin_camera.json"), ref = scratch("spin_render.png"),
             script = scratch("spin_script.txt");
  for (const auto& f : {cache, shot, camera, ref}) std::filesystem::remove(f);
  REQUIRE(run(precompute + " builtin:heart --out " + cache.string() + " > /dev/null") == 0);
  std::ofstream(script) << "0 spin 12 7.5\n0 screenshot " << shot.string() << "\n0 save-camera "
                        << camera.string() << "\n0.2 quit\n";
  const std::string command = std::string(kXvfb) + view + " builtin:heart --cache " +
                              cache.string() + " --field radial_strain --tf three-band " +
                              "--size 96x72 --script " + script.string() + " > /dev/null";
  CAPTURE(command);
  REQUIRE(run(command) == 0);
  // The spin turned the camera by 90° in azimuth.
  auto saved = readCamera(camera);
  REQUIRE(saved.ok());
  const Box3 bounds = heartBounds();
  const Camera expected = orbitCamera(bounds, {120.0, 20.0, 0.0, {0.0, 0.0, 1.0}});
  CHECK(cameraDistance(*saved, expected) < 1e-9 * bounds.diagonal());
  REQUIRE(run(render + " builtin:heart --mode proxy --cache " + cache.string() +
              " --field radial_strain --tf three-band --size 96x72 --json > /dev/null " +
              "--camera " + camera.string() + " --out " + ref.string()) == 0);
  auto a = readImage(shot), b = readImage(ref);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  const ImageDifference same = compareImages(*a, *b, 1.0 / 255.0 + 1e-6);
  CAPTURE(same.rmse, same.maxAbsError);
  CHECK(same.rmse <= 1.0 / 255.0);
  CHECK(same.maxAbsError <= 1.0 / 255.0 + 1e-6);
  const ImageDifference content = compareImages(*a, Image(a->width(), a->height()), 1.0 / 255.0);
  CHECK(content.fractionAboveThreshold > 0.05);
  std::filesystem::remove(cache);
}

TEST_CASE("xiray-view under Xvfb: the element edges are xiray-render --edges's", "[gpu]") {
  // `edges on` in a script, then a screenshot: the same pixels as xiray-render --edges at the
  // saved camera (the edges are drawn on the CPU over the same frame), and not the plain frame.
  const std::string view = tool("xiray-view").string();
  const std::string render = tool("xiray-render").string();
  const auto shot = scratch("edges_view.png"), camera = scratch("edges_camera.json"),
             ref = scratch("edges_render.png"), plain = scratch("edges_plain.png"),
             script = scratch("edges_script.txt");
  for (const auto& f : {shot, camera, ref, plain}) std::filesystem::remove(f);
  std::ofstream(script) << "0 orbit 20 5\n0 edges on\n0 screenshot " << shot.string()
                        << "\n0 save-camera " << camera.string() << "\n0.2 quit\n";
  const std::string command = std::string(kXvfb) + view + " builtin:heart --mode direct " +
                              "--tf viridis --size 96x72 --script " + script.string();
  CAPTURE(command);
  REQUIRE(run(command) == 0);
  const std::string base = render + " builtin:heart --mode direct --tf viridis --size 96x72 " +
                           "--json > /dev/null --camera " + camera.string();
  REQUIRE(run(base + " --edges --out " + ref.string()) == 0);
  REQUIRE(run(base + " --out " + plain.string()) == 0);
  auto a = readImage(shot), b = readImage(ref), c = readImage(plain);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  REQUIRE(c.ok());
  const ImageDifference same = compareImages(*a, *b, 1.0 / 255.0 + 1e-6);
  CAPTURE(same.rmse, same.maxAbsError);
  CHECK(same.maxAbsError <= 1.0 / 255.0 + 1e-6);
  const ImageDifference edged = compareImages(*a, *c, 0.1);
  CAPTURE(edged.fractionAboveThreshold);
  CHECK(edged.fractionAboveThreshold > 0.02);
}

TEST_CASE("xiray-view under Xvfb: the surface map is xiray-render --surface's", "[gpu]") {
  // The script turns the map on (circumferential strain on ξ3 = 1 with two isolines); the
  // screenshot waits for its values, computed in the background, and equals xiray-render
  // --surface at the saved camera.
  const std::string view = tool("xiray-view").string();
  const std::string render = tool("xiray-render").string();
  const auto shot = scratch("surface_view.png"), camera = scratch("surface_camera.json"),
             ref = scratch("surface_render.png"), script = scratch("surface_script.txt");
  for (const auto& f : {shot, camera, ref}) std::filesystem::remove(f);
  std::ofstream(script) << "0 orbit 10 15\n0 surface circumferential_strain\n"
                        << "0 surface-faces xi3=1\n0 isolines -0.2,-0.15\n0 screenshot "
                        << shot.string() << "\n0 save-camera " << camera.string()
                        << "\n0.2 quit\n";
  const std::string command = std::string(kXvfb) + view + " builtin:heart --mode direct " +
                              "--tf cool-warm --size 64x48 --script " + script.string();
  CAPTURE(command);
  REQUIRE(run(command) == 0);
  REQUIRE(run(render + " builtin:heart --mode direct --tf cool-warm --size 64x48 --json " +
              "> /dev/null --camera " + camera.string() + " --surface circumferential_strain " +
              "--surface-faces xi3=1 --isolines=-0.2,-0.15 --out " + ref.string()) == 0);
  auto a = readImage(shot), b = readImage(ref);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  const ImageDifference same = compareImages(*a, *b, 1.0 / 255.0 + 1e-6);
  CAPTURE(same.rmse, same.maxAbsError);
  CHECK(same.maxAbsError <= 1.0 / 255.0 + 1e-6);
  const ImageDifference content = compareImages(*a, Image(a->width(), a->height()), 1.0 / 255.0);
  CHECK(content.fractionAboveThreshold > 0.05);
}

TEST_CASE("Vulkan context for the viewer: missing extensions are named, headless is unchanged",
          "[gpu]") {
  auto noInstanceExtension =
      VulkanContextBuilder().addInstanceExtensions({"VK_XIRAY_no_such_instance_extension"}).build();
  REQUIRE_FALSE(noInstanceExtension.ok());
  CAPTURE(noInstanceExtension.error());
  CHECK(noInstanceExtension.error().find("VK_XIRAY_no_such_instance_extension") !=
        std::string::npos);
  auto noDeviceExtension =
      VulkanContextBuilder().addDeviceExtension("VK_XIRAY_no_such_device_extension").build();
  REQUIRE_FALSE(noDeviceExtension.ok());
  CAPTURE(noDeviceExtension.error());
  CHECK(noDeviceExtension.error().find("device extension VK_XIRAY_no_such_device_extension is "
                                       "missing") != std::string::npos);
  // The surface extension every loader with WSI offers, without a surface: still headless.
  auto plain = VulkanContextBuilder().addInstanceExtensions({"VK_KHR_surface"}).build();
  REQUIRE(plain.ok());
  CHECK((*plain)->surface() == VK_NULL_HANDLE);
  CHECK((*plain)->queue() != VK_NULL_HANDLE);
}
