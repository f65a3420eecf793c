// Depth peeling on the Vulkan device (lavapipe here) against the CPU's exact segments
// (core/segments.h): per pixel, the list of layers (element, entry/exit, s) must match the
// segment ends, in order, with ties between neighbouring elements exit-before-entry.
#include <algorithm>
#include <cstdio>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/segments.h"
#include "runtime/depth_peeling.h"
#include "tests/runtime/gpu_test_context.h"

using namespace xiray;

namespace {

struct Event {
  int element;
  bool entry;
  double s;
};

// The CPU's segment ends of one ray, in the peeling's order: s, then exit before entry, then
// element (coincident faces give the same s on the CPU).
std::vector<Event> cpuEvents(const RaySegmenter& segmenter, const Ray& ray,
                             SegmentWorkspace& ws, std::vector<RaySegment>& segments) {
  segmenter.trace(ray.origin, ray.direction, ws, segments);
  std::vector<Event> events;
  for (const RaySegment& seg : segments) {
    if (seg.faceIn >= 0) events.push_back({seg.element, true, seg.sIn});
    if (seg.faceOut >= 0) events.push_back({seg.element, false, seg.sOut});
  }
  std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    if (a.s != b.s) return a.s < b.s;
    if (a.entry != b.entry) return !a.entry;
    return a.element < b.element;
  });
  return events;
}

}  // namespace

TEST_CASE("Depth peeling: per-pixel layers match the CPU exact segments on the heart", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const int size = 48;
  for (bool orthographic : {false, true}) {
    CAPTURE(orthographic);
    OrbitParameters orbit;
    orbit.azimuthDegrees = 35.0;
    orbit.elevationDegrees = 25.0;
    const Camera camera = orbitCamera(heart->bounds(), orbit, 30.0, orthographic);
    Result<std::unique_ptr<DepthPeeler>> peeler = DepthPeeler::create(ctx, *heart);
    REQUIRE(peeler.ok());
    Result<std::unique_ptr<LayerRecorder>> recorder =
        LayerRecorder::create(ctx, **peeler, camera, size, size, 16);
    REQUIRE(recorder.ok());
    Result<PeelStatistics> stats = (*peeler)->peel(camera, size, size, **recorder);
    if (!stats) FAIL(stats.error());
    const auto lists = (*recorder)->lists();

    const RaySegmenter segmenter(*heart);
    SegmentWorkspace ws;
    std::vector<RaySegment> segments;
    const double diag = heart->bounds().diagonal();
    // Float s refined on the exact face: 1e-4 of the diagonal (≈ 0.01 mm on a 100 mm heart).
    const double tolS = 1e-4 * diag;
    int covered = 0, mismatched = 0, interiorTies = 0;
    size_t longest = 0;
    double maxError = 0.0;
    std::string firstMismatch;
    for (int py = 0; py < size; ++py)
      for (int px = 0; px < size; ++px) {
        const std::vector<Event> cpu = cpuEvents(segmenter, camera.ray(px, py, size, size), ws,
                                                 segments);
        const auto& gpu = lists[py * size + px];
        longest = std::max(longest, gpu.size());
        if (cpu.empty() && gpu.empty()) continue;
        ++covered;
        bool same = cpu.size() == gpu.size();
        double pixelError = 0.0;
        for (size_t k = 0; same && k < cpu.size(); ++k) {
          same = int(gpu[k].ids.x) == cpu[k].element && (gpu[k].ids.z == 1) == cpu[k].entry;
          pixelError = std::max(pixelError, std::abs(double(gpu[k].xiS.w) - cpu[k].s));
          if (k > 0 && cpu[k].s == cpu[k - 1].s) ++interiorTies;
        }
        if (same && pixelError <= tolS) {
          maxError = std::max(maxError, pixelError);
        } else {
          ++mismatched;
          if (firstMismatch.empty() || (px == size / 2 && py == size / 2)) {
            char line[160];
            std::snprintf(line, sizeof line, "pixel (%d, %d): cpu", px, py);
            firstMismatch = line;
            for (const Event& ev : cpu) {
              std::snprintf(line, sizeof line, " [e%d %s %.4f]", ev.element,
                            ev.entry ? "in" : "out", ev.s);
              firstMismatch += line;
            }
            firstMismatch += "; gpu";
            for (const gpu::LayerRecord& r : gpu) {
              std::snprintf(line, sizeof line, " [e%u %s %.4f f%u r%u]", r.ids.x,
                            r.ids.z ? "in" : "out", r.xiS.w, r.ids.y, r.ids.w);
              firstMismatch += line;
            }
          }
        }
      }
    std::string perLayer;
    for (uint64_t n : stats->pixelsPerLayer) perLayer += std::to_string(n) + " ";
    CAPTURE(covered, mismatched, maxError, interiorTies, stats->layers, longest, firstMismatch,
            perLayer);
    // The heart fills a good part of the view; rays cross shared faces (ties) often.
    REQUIRE(covered > size * size / 5);
    REQUIRE(interiorTies > 100);
    // Silhouette pixels may differ (flat triangles vs the curved surface): at most 3 %.
    REQUIRE(mismatched <= covered * 3 / 100);
    REQUIRE(maxError <= tolS);
    // Peeling stopped by the empty layer right after the deepest layer.
    REQUIRE(size_t(stats->layers) == longest);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Depth peeling: bad arguments are errors", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Model empty;
  empty.name = "empty";
  Result<std::unique_ptr<DepthPeeler>> none = DepthPeeler::create(ctx, empty);
  REQUIRE(!none.ok());
  CAPTURE(none.error());
  REQUIRE(none.error().find("empty") != std::string::npos);
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  DepthPeelingOptions options;
  options.tessellation = 1;
  Result<std::unique_ptr<DepthPeeler>> bad = DepthPeeler::create(ctx, *heart, options);
  REQUIRE(!bad.ok());
  REQUIRE(bad.error().find("tessellation") != std::string::npos);
}

TEST_CASE("Depth peeling: pass timings at 128² and 512²", "[gpu][slow]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const Camera camera = orbitCamera(heart->bounds(), OrbitParameters{});
  Result<std::unique_ptr<DepthPeeler>> peeler = DepthPeeler::create(ctx, *heart);
  REQUIRE(peeler.ok());
  for (int size : {128, 512}) {
    Result<std::unique_ptr<LayerRecorder>> recorder =
        LayerRecorder::create(ctx, **peeler, camera, size, size, 16);
    REQUIRE(recorder.ok());
    Result<PeelStatistics> stats = (*peeler)->peel(camera, size, size, **recorder);
    REQUIRE(stats.ok());
    REQUIRE(stats->layers > 0);
    std::printf("depth peeling %dx%d on %s: %d layers, %d triangles, %llu fragments; gather "
                "%.2f ms, sort %.2f ms, per layer select %.2f ms, record %.2f ms; total %.1f ms\n",
                size, size, ctx.deviceName().c_str(), stats->layers, (*peeler)->triangleCount(),
                static_cast<unsigned long long>(stats->fragments), stats->gatherMs, stats->sortMs,
                (stats->peelMs() - stats->gatherMs - stats->sortMs) / stats->layers,
                stats->consumerMs() / stats->layers, stats->totalMs());
    REQUIRE(stats->totalMs() > 0.0);
  }
}

TEST_CASE("Depth peeling: the fragment arrays grow when a view needs more, same layers", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  // An orthographic close-up of the middle of the heart: most rays cross the wall twice, so
  // there are more fragments than the first guess of the arrays (2 per pixel) holds.
  Camera camera = orbitCamera(heart->bounds(), OrbitParameters{}, 30.0, true);
  camera.viewHeight *= 0.05;
  const int size = 64;
  Result<std::unique_ptr<DepthPeeler>> peeler = DepthPeeler::create(ctx, *heart);
  REQUIRE(peeler.ok());
  std::vector<std::vector<gpu::LayerRecord>> lists[2];
  PeelStatistics stats[2];
  for (int run = 0; run < 2; ++run) {
    Result<std::unique_ptr<LayerRecorder>> recorder =
        LayerRecorder::create(ctx, **peeler, camera, size, size, 32);
    REQUIRE(recorder.ok());
    Result<PeelStatistics> s = (*peeler)->peel(camera, size, size, **recorder);
    if (!s) FAIL(s.error());
    stats[run] = *s;
    lists[run] = (*recorder)->lists();
  }
  CAPTURE(stats[0].fragments, stats[0].layers);
  REQUIRE(stats[0].fragments > uint64_t(2 * size * size));
  CHECK(stats[0].gathers == 2);  // grown, then gathered again
  CHECK(stats[1].gathers == 1);  // the grown arrays are kept
  CHECK(stats[1].fragments == stats[0].fragments);
  int covered = 0;
  size_t recorded = 0;
  for (size_t p = 0; p < lists[0].size(); ++p) {
    covered += lists[0][p].size() >= 4 ? 1 : 0;
    recorded += lists[0][p].size();
    REQUIRE(lists[0][p].size() == lists[1][p].size());
    for (size_t k = 0; k < lists[0][p].size(); ++k) {
      REQUIRE(lists[0][p][k].ids.x == lists[1][p][k].ids.x);
      REQUIRE(lists[0][p][k].xiS.w == lists[1][p][k].xiS.w);
    }
  }
  CHECK(covered >= size * size * 9 / 10);
  // Every fragment is a layer but for the duplicates of a tie (the same key twice).
  CHECK(recorded <= stats[0].fragments);
  CHECK(recorded >= stats[0].fragments * 9 / 10);
}
