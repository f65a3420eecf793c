#include "runtime/reference_renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <mutex>
#include <new>
#include <optional>
#include <sstream>
#include <utility>

#include <unistd.h>

#include "core/parallel.h"
#include "core/progress.h"

namespace xiray {

namespace {

/// A byte count as "123", "123K", "4M" or "16G" (binary units); nullopt on anything else.
std::optional<uint64_t> parseByteCount(const std::string& text) {
  size_t used = 0;
  unsigned long long value = 0;
  try {
    if (text.empty() || text[0] < '0' || text[0] > '9') return std::nullopt;
    value = std::stoull(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  int shift = 0;
  if (used + 1 == text.size()) {
    const char unit = text[used];
    shift = unit == 'K' || unit == 'k' ? 10 : unit == 'M' ? 20 : unit == 'G' ? 30 : -1;
    if (shift < 0) return std::nullopt;
  } else if (used != text.size()) {
    return std::nullopt;
  }
  if (value > (std::numeric_limits<uint64_t>::max() >> shift)) return std::nullopt;
  return static_cast<uint64_t>(value) << shift;
}

/// The first number in `path` (a cgroup file: "max" or a byte count); nullopt where there is
/// none.
std::optional<uint64_t> readNumberFile(const char* path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word)) return std::nullopt;
  return parseByteCount(word);
}

}  // namespace

MemoryBudget hostMemoryBudget() {
  MemoryBudget budget;
  uint64_t available = 0;
  std::string source;
  {
    std::ifstream meminfo("/proc/meminfo");
    std::string key, unit;
    unsigned long long kib = 0;
    while (meminfo >> key >> kib) {
      std::getline(meminfo, unit);
      if (key == "MemAvailable:") {
        available = static_cast<uint64_t>(kib) * 1024;
        source = "MemAvailable " + formatByteCount(available);
        break;
      }
    }
  }
  if (available == 0) {
    const long pages = sysconf(_SC_AVPHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0) {
      available = static_cast<uint64_t>(pages) * static_cast<uint64_t>(page);
      source = "available physical memory " + formatByteCount(available);
    }
  }
  if (available > 0) {
    budget.bytes = available - available / 10;
    budget.source = source + " less a tenth left to the rest of the system";
  }
  // cgroup v2, then v1 (whose "no limit" is a huge number, which the min below ignores).
  for (const auto& [limitFile, usageFile] :
       {std::pair{"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"},
        std::pair{"/sys/fs/cgroup/memory/memory.limit_in_bytes",
                  "/sys/fs/cgroup/memory/memory.usage_in_bytes"}}) {
    const auto limit = readNumberFile(limitFile), usage = readNumberFile(usageFile);
    if (!limit || !usage) continue;
    const uint64_t left = *limit > *usage ? *limit - *usage : 0;
    if (budget.bytes == 0 || left < budget.bytes) {
      budget.bytes = left;
      budget.source = "the cgroup memory limit " + formatByteCount(*limit) + " less " +
                      formatByteCount(*usage) + " in use";
    }
    break;
  }
  if (const char* env = std::getenv("XIRAY_MEMORY_LIMIT"); env && *env) {
    const auto limit = parseByteCount(env);
    if (!limit) {
      budget.source += "; XIRAY_MEMORY_LIMIT='" + std::string(env) +
                       "' ignored: expected a byte count such as 512M or 8G";
    } else if (budget.bytes == 0 || *limit < budget.bytes) {
      budget.bytes = *limit;
      budget.source = "XIRAY_MEMORY_LIMIT=" + std::string(env);
    }
  }
  return budget;
}

std::string formatByteCount(uint64_t bytes) {
  char text[32];
  const double b = static_cast<double>(bytes);
  if (bytes >= (uint64_t{1} << 30))
    std::snprintf(text, sizeof(text), "%.1f GiB", b / (uint64_t{1} << 30));
  else if (bytes >= (uint64_t{1} << 20))
    std::snprintf(text, sizeof(text), "%.1f MiB", b / (uint64_t{1} << 20));
  else if (bytes >= (uint64_t{1} << 10))
    std::snprintf(text, sizeof(text), "%.1f KiB", b / (uint64_t{1} << 10));
  else
    std::snprintf(text, sizeof(text), "%llu B", static_cast<unsigned long long>(bytes));
  return text;
}

Status checkHostMemory(uint64_t bytes, const std::string& what) {
  const MemoryBudget budget = hostMemoryBudget();
  if (budget.bytes == 0 || bytes <= budget.bytes) return Ok{};
  return Error{what + " needs " + formatByteCount(bytes) + " (" + std::to_string(bytes) +
               " bytes) of memory, but only " + formatByteCount(budget.bytes) + " (" +
               std::to_string(budget.bytes) + " bytes) can be used (" + budget.source + ")"};
}

void RenderStatistics::add(const RenderStatistics& o) {
  rays += o.rays;
  raysHit += o.raysHit;
  segments += o.segments;
  samples += o.samples;
  newtonIterations += o.newtonIterations;
  newtonRetries += o.newtonRetries;
  newtonFailures += o.newtonFailures;
  terminatedEarly += o.terminatedEarly;
}

Result<std::pair<double, double>> scalarFieldRange(const Model& model, const ScalarFieldRef& ref) {
  switch (ref.kind) {
    case ScalarFieldRef::Kind::Xi:
      return std::pair{0.0, 1.0};
    case ScalarFieldRef::Kind::FieldComponent: {
      if (ref.field < 0 || ref.field >= static_cast<int>(model.fields.size()))
        return Error{"field '" + ref.label + "': index out of range"};
      std::vector<double> lo, hi;
      model.fields[ref.field].range(lo, hi);
      if (ref.component >= static_cast<int>(lo.size()) || lo[ref.component] > hi[ref.component])
        return Error{"field '" + ref.label + "' is defined on no element"};
      return std::pair{lo[ref.component], hi[ref.component]};
    }
    case ScalarFieldRef::Kind::FieldMagnitude:
    case ScalarFieldRef::Kind::JacobianDeterminant: {
      double lo = 1e300, hi = -1e300;
      constexpr int n = 5;
      for (int e = 0; e < static_cast<int>(model.elements.size()); ++e)
        for (int k = 0; k < n; ++k)
          for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
              double v;
              const Eigen::Vector3d xi(i / (n - 1.0), j / (n - 1.0), k / (n - 1.0));
              if (!evaluateScalar(model, ref, e, xi, v) || !std::isfinite(v)) continue;
              lo = std::min(lo, v);
              hi = std::max(hi, v);
            }
      if (lo > hi) return Error{"field '" + ref.label + "' is defined on no element"};
      return std::pair{lo, hi};
    }
  }
  return Error{"field '" + ref.label + "': unknown kind"};
}

bool integrateSegmentReference(const Model& model, const ScalarFieldRef& field,
                               const TransferFunction& tf,
                               const PreintegrationTable* preintegration, const Ray& ray,
                               const RaySegment& seg, const ResolvedSteps& steps,
                               const NewtonOptions& newton, Eigen::Vector4d& acc,
                               RenderStatistics& stats) {
  NewtonOptions given = newton;
  given.initialGuess = InitialGuess::Given;
  NewtonOptions grid = newton;
  grid.initialGuess = InitialGuess::BestOfGrid;
  const Element& element = model.elements[seg.element];
  Eigen::Vector3d xiPrev = seg.xiIn;
  double sPrev = seg.sIn;
  // Pre-integrated: the chain of intervals (core/preintegration.h) from the entry, whose ξ is
  // exact.
  const double perReferenceStep = 1.0 / steps.referenceStep, halfStep = 0.5 * steps.step;
  IntervalChain chain;
  chain.s = seg.sIn;
  chain.open =
      preintegration && evaluateScalar(model, field, seg.element, seg.xiIn, chain.value);
  double front, back, length;
  for (int64_t k = firstSampleIndex(seg.sIn, steps.step);; ++k) {
    const double s = samplePosition(k, steps.step);
    if (s >= seg.sOut) break;
    const Eigen::Vector3d x = ray.at(s);
    const Eigen::Vector3d guess = predictXi(element, xiPrev, (s - sPrev) * ray.direction);
    InverseResult r = inverseMap(element, x, given, guess);
    stats.newtonIterations += r.iterations;
    if (r.status != InverseStatus::Inside) {
      ++stats.newtonRetries;
      r = inverseMap(element, x, grid);
      stats.newtonIterations += r.iterations;
      if (r.status != InverseStatus::Inside) ++stats.newtonFailures;
    }
    const bool inside = r.status == InverseStatus::Inside;
    if (inside) {
      xiPrev = r.xi;
      sPrev = s;
    }
    double v = 0.0;
    const bool defined = inside && evaluateScalar(model, field, seg.element, r.xi, v);
    if (preintegration) {
      if (chainStep(chain, s, defined, v, halfStep, front, back, length))
        compositeInterval(acc, *preintegration, front, back, length * perReferenceStep);
    } else if (defined) {
      compositeSample(acc, tf.lookup(v), steps.stepRatio);
    }
    if (defined) ++stats.samples;
    if (rayTerminated(acc)) return true;
  }
  double vOut = 0.0;
  const bool exitKnown =
      preintegration && evaluateScalar(model, field, seg.element, seg.xiOut, vOut);
  if (preintegration && chainEnd(chain, seg.sOut, exitKnown, vOut, halfStep, front, back, length)) {
    compositeInterval(acc, *preintegration, front, back, length * perReferenceStep);
    if (rayTerminated(acc)) return true;
  }
  return false;
}

ReferenceRenderer::ReferenceRenderer(const Model& model, const SegmentOptions& segmentOptions)
    : model_(model), segmenter_(model, segmentOptions) {}

Eigen::Vector4d ReferenceRenderer::renderRay(const Ray& ray, const ScalarFieldRef& field,
                                             const TransferFunction& tf,
                                             const PreintegrationTable* preintegration,
                                             const ResolvedSteps& steps,
                                             const ReferenceOptions& options,
                                             SegmentWorkspace& workspace,
                                             std::vector<RaySegment>& segments,
                                             RenderStatistics& stats) const {
  ++stats.rays;
  segmenter_.trace(ray.origin, ray.direction, workspace, segments, 0.0);
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  if (!segments.empty()) ++stats.raysHit;
  stats.segments += static_cast<int64_t>(segments.size());
  for (const RaySegment& seg : segments)
    if (integrateSegmentReference(model_, field, tf, preintegration, ray, seg, steps,
                                  options.newton, acc, stats)) {
      ++stats.terminatedEarly;
      break;
    }
  return finishRay(acc, options.background);
}

Result<Image> ReferenceRenderer::render(const Camera& camera, int width, int height,
                                        const ScalarFieldRef& field,
                                        const TransferFunction& transferFunction,
                                        const ReferenceOptions& options,
                                        RenderStatistics* statistics) const {
  const auto start = std::chrono::steady_clock::now();
  if (width <= 0 || height <= 0 || width > 32768 || height > 32768) {
    std::ostringstream m;
    m << "reference render: expected an image size in 1..32768, found " << width << "x" << height;
    return Error{m.str()};
  }
  if (!camera.valid())
    return Error{"reference render: the camera is invalid (eye = centre, up parallel to the "
                 "view direction, or a bad field of view / view height)"};
  if (options.tileSize <= 0) return Error{"reference render: expected tileSize > 0"};
  TransferFunction tf = transferFunction;
  if (auto v = tf.validate(); !v) return Error{v.error()};
  if (tf.rescale) {
    auto range = scalarFieldRange(model_, field);
    if (!range) return Error{range.error()};
    tf = tf.rescaledTo(range->first, range->second);
  }
  auto steps = resolveSteps(model_.bounds(), options.integral, tf);
  if (!steps) return Error{steps.error()};
  const std::optional<PreintegrationTable> table = preintegrationFor(steps->method, tf);
  const PreintegrationTable* preintegration = table ? &*table : nullptr;

  const uint64_t imageBytes = static_cast<uint64_t>(width) * height * sizeof(Rgba);
  {
    std::ostringstream what;
    what << "reference render: a " << width << "x" << height << " image (" << sizeof(Rgba)
         << " bytes per pixel)";
    if (auto s = checkHostMemory(imageBytes, what.str()); !s) return Error{s.error()};
  }
  Image image;
  try {
    image = Image(width, height);
  } catch (const std::bad_alloc&) {
    std::ostringstream m;
    m << "reference render: out of memory allocating a " << width << "x" << height
      << " image (" << formatByteCount(imageBytes) << ")";
    return Error{m.str()};
  }
  const int tilesX = (width + options.tileSize - 1) / options.tileSize;
  const int tilesY = (height + options.tileSize - 1) / options.tileSize;
  const size_t tiles = static_cast<size_t>(tilesX) * tilesY;
  RenderStatistics total;
  std::mutex totalMutex;
  ProgressBar progress("reference", tiles, options.progress);
  parallelFor(tiles, options.threads, [&](size_t t) {
    // Per-tile scratch: allocated once per tile, reused by every ray of the tile.
    SegmentWorkspace workspace;
    std::vector<RaySegment> segments;
    RenderStatistics local;
    const int x0 = static_cast<int>(t % tilesX) * options.tileSize;
    const int y0 = static_cast<int>(t / tilesX) * options.tileSize;
    const int x1 = std::min(width, x0 + options.tileSize);
    const int y1 = std::min(height, y0 + options.tileSize);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const Eigen::Vector4d c = renderRay(camera.ray(x, y, width, height), field, tf,
                                            preintegration, *steps, options, workspace,
                                            segments, local);
        image.at(x, y) = {static_cast<float>(c[0]), static_cast<float>(c[1]),
                          static_cast<float>(c[2]), static_cast<float>(c[3])};
      }
    {
      std::lock_guard lock(totalMutex);
      total.add(local);
    }
    progress.advance();
  });
  progress.finish();
  total.step = steps->step;
  total.referenceStep = steps->referenceStep;
  total.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (statistics) *statistics = total;
  return image;
}

Result<Image> ReferenceRenderer::renderConverged(const Camera& camera, int width, int height,
                                                const ScalarFieldRef& field,
                                                const TransferFunction& transferFunction,
                                                const ReferenceOptions& options,
                                                double tolerance, int maxHalvings,
                                                Convergence* converged,
                                                RenderStatistics* statistics) const {
  if (!(tolerance > 0.0) || maxHalvings < 1 || maxHalvings > 20)
    return Error{"converged reference: expected a tolerance > 0 and 1..20 halvings"};
  ReferenceOptions o = options;
  TransferFunction tf = transferFunction;
  if (auto v = tf.validate(); !v) return Error{v.error()};
  auto steps = resolveSteps(model_.bounds(), options.integral, tf);
  if (!steps) return Error{steps.error()};
  // Δref stays the first step's, so that every image has the same opacity scale.
  o.integral.step = steps->step;
  o.integral.referenceStep = steps->referenceStep;
  Convergence c;
  RenderStatistics last;
  Result<Image> previous = render(camera, width, height, field, tf, o, &last);
  if (!previous) return previous;
  c.seconds = last.seconds;
  c.step = o.integral.step;
  std::ostringstream tried;
  for (int h = 1; h <= maxHalvings; ++h) {
    o.integral.step *= 0.5;
    Result<Image> next = render(camera, width, height, field, tf, o, &last);
    if (!next) return next;
    c.seconds += last.seconds;
    const double change = compareImages(*previous, *next, 1.0).rmse;
    c.history.push_back({o.integral.step, change});
    tried << (h > 1 ? ", " : "") << "step " << o.integral.step << ": " << change;
    c.step = o.integral.step;
    c.change = change;
    c.halvings = h;
    previous = std::move(next);
    if (change < tolerance) {
      if (converged) *converged = c;
      if (statistics) *statistics = last;
      return previous;
    }
  }
  std::ostringstream m;
  m << "converged reference: the image still changed by more than " << tolerance
    << " (RMSE) after " << maxHalvings << " halvings of the step (" << tried.str()
    << "); expected convergence (raise the halvings, or a coarser tolerance)";
  return Error{m.str()};
}

}  // namespace xiray
