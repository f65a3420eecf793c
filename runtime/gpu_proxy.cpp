#include "runtime/gpu_proxy.h"

#include <algorithm>
#include <bit>
#include <string>
#include <tuple>
#include <vector>

#include "core/model_hash.h"
#include "runtime/gpu_direct.h"
#include "runtime/reference_renderer.h"
#include "shaders/shared/proxy.h"
#include "shaders/shared/specialization.h"

namespace xiray {

static_assert(gpu::kProxyInvalid == kInvalidProxy);
static_assert(gpu::kProxyMaxControlPoints <= kMaxControlPoints);
static_assert(gpu::kProxyLookupBlend == 0u && gpu::kProxyLookupNearest == 1u);
static_assert(gpu::kProxyBaselineXiChord == uint32_t(ProxyBaseline::XiChord) &&
              gpu::kProxyBaselineCoordinates == uint32_t(ProxyBaseline::Coordinates) &&
              gpu::kProxyBaselinePolynomial == uint32_t(ProxyBaseline::Polynomial) &&
              gpu::kProxyBaselineSpline == uint32_t(ProxyBaseline::Spline));
static_assert(gpu::kProxyMaxBaselineDegree == kProxyMaxBaselineDegree);
static_assert(gpu::kProxyMaxStations == kProxyMaxStations);
static_assert(gpu::kProxyCounterCount > gpu::kCounterFallbackSegments &&
              gpu::kCounterSegments >= gpu::kCounterCount);

namespace {

// The bindings of the proxy kernels: the element buffers, the table, the layer images, the
// pixel state, the transfer function and the counters (+ the lists for the list kernels).
std::vector<ResourceBinding> proxyBindings(bool list) {
  std::vector<ResourceBinding> bindings = elementBindings(false);
  bindings.insert(bindings.end(), std::begin(kProxyTableBindings), std::end(kProxyTableBindings));
  bindings.push_back({gpu::kBindingLayerIds, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE});
  bindings.push_back({gpu::kBindingLayerXiS, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE});
  bindings.push_back({gpu::kBindingDirectState, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
  bindings.push_back({gpu::kBindingTransferFunction, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER});
  bindings.push_back({gpu::kBindingDirectCounters, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
  if (list)
    bindings.insert(bindings.end(), std::begin(kSegmentListBindings),
                    std::end(kSegmentListBindings));
  return bindings;
}

}  // namespace

Result<GpuProxyTable> GpuProxyTable::upload(const VulkanContext& ctx, const ProxyTable& table) {
  if (!table.consistent())
    return Error{"proxy table: shapes do not agree with k = " + std::to_string(table.facePoints) +
                 ", C = " + std::to_string(table.controlPoints) + ", E = " +
                 std::to_string(table.elementCount)};
  if (table.controlPoints > gpu::kProxyMaxControlPoints)
    return Error{"proxy table: C = " + std::to_string(table.controlPoints) +
                 " control points, the GPU lookup takes at most " +
                 std::to_string(gpu::kProxyMaxControlPoints)};
  const size_t clusters = table.clusterCount();
  for (size_t i = 0; i < table.cluster.size(); ++i)
    if (table.cluster[i] != kInvalidProxy && table.cluster[i] >= clusters)
      return Error{"proxy table: cluster index " + std::to_string(table.cluster[i]) +
                   " of proxy " + std::to_string(i) + " is not below K = " +
                   std::to_string(clusters)};
  GpuProxyTable g;
  std::vector<uint32_t> affine(table.affine.begin(), table.affine.end());
  // Uniform texel buffers (shaders/proxy.glsl): uint and float tables one value per texel.
  Result<GpuBuffer> a =
      GpuBuffer::texelsFromSpan(ctx, std::span<const uint32_t>(affine), VK_FORMAT_R32_UINT);
  Result<GpuBuffer> c =
      GpuBuffer::texelsFromSpan(ctx, std::span<const uint32_t>(table.cluster), VK_FORMAT_R32_UINT);
  Result<GpuBuffer> m = GpuBuffer::texelsFromSpan(ctx, std::span<const float>(table.centroids),
                                                  VK_FORMAT_R32_SFLOAT);
  // Baseline rows: M row r in xyz, row 0's w = the baseline kind.
  std::vector<float> rows(static_cast<size_t>(table.elementCount) * 12, 0.0f);
  for (int e = 0; e < table.elementCount; ++e) {
    const Eigen::Matrix3d matrix = table.baselineMatrixOf(e);
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) rows[e * 12 + r * 4 + col] = float(matrix(r, col));
    rows[e * 12 + 3] = float(table.baseline[e]);
    rows[e * 12 + 7] = float(table.stationsOf(e));  // shaders/proxy.glsl proxyStationCount
  }
  Result<GpuBuffer> l = GpuBuffer::texelsFromSpan(ctx, std::span<const float>(rows),
                                                  VK_FORMAT_R32G32B32A32_SFLOAT);
  // Polynomial and spline baselines: per element the box centre, the half width, T
  // polynomial coefficients, then n³ spline control points.
  std::vector<float> poly(4, 0.0f);
  if (table.baselineDegree > 0 || table.baselineSplineSize > 0) {
    const size_t terms = proxyBaselineTerms(table.baselineDegree);
    const size_t n = table.baselineSplineSize, points = n * n * n;
    const size_t stride = 2 + terms + points;
    poly.assign(static_cast<size_t>(table.elementCount) * stride * 4, 0.0f);
    for (int e = 0; e < table.elementCount; ++e) {
      float* v = &poly[e * stride * 4];
      const double* domain = &table.baselineDomain[e * 6];
      for (int d = 0; d < 3; ++d) {
        v[d] = float(domain[d]);
        // An element with another baseline has zeros here; keep the division finite.
        v[4 + d] = domain[3 + d] > 0.0 ? float(domain[3 + d]) : 1.0f;
      }
      for (size_t t = 0; t < terms; ++t)
        for (int d = 0; d < 3; ++d)
          v[(2 + t) * 4 + d] = float(table.baselinePolynomial[(e * terms + t) * 3 + d]);
      for (size_t c = 0; c < points; ++c)
        for (int d = 0; d < 3; ++d)
          v[(2 + terms + c) * 4 + d] = float(table.baselineSpline[(e * points + c) * 3 + d]);
    }
  }
  Result<GpuBuffer> pb = GpuBuffer::texelsFromSpan(ctx, std::span<const float>(poly),
                                                   VK_FORMAT_R32G32B32A32_SFLOAT);
  for (const Result<GpuBuffer>* b : {&a, &c, &m, &l, &pb})
    if (!*b) return Error{"proxy table: " + b->error()};
  g.baselines = std::move(*l);
  g.polynomials = std::move(*pb);
  g.baselineDegree = table.baselineDegree;
  g.baselineSpline = table.baselineSplineSize;
  g.affine = std::move(*a);
  g.clusters = std::move(*c);
  g.centroids = std::move(*m);
  g.facePoints = table.facePoints;
  g.controlPoints = table.controlPoints;
  g.elementCount = table.elementCount;
  g.clusterCount = static_cast<uint32_t>(clusters);
  return g;
}

void GpuProxyTable::bindTo(const PipelineResources& resources) const {
  resources.setTexelBuffer(gpu::kBindingProxyAffine, affine);
  resources.setTexelBuffer(gpu::kBindingProxyClusters, clusters);
  resources.setTexelBuffer(gpu::kBindingProxyCentroids, centroids);
  resources.setTexelBuffer(gpu::kBindingProxyBaseline, baselines);
  resources.setTexelBuffer(gpu::kBindingProxyPolynomial, polynomials);
}

Result<std::unique_ptr<ProxyRenderer>> ProxyRenderer::create(const VulkanContext& ctx,
                                                             const Model& model,
                                                             const ScalarFieldRef& field,
                                                             const ProxyTable& proxyTable,
                                                             const DepthPeelingOptions& peeling) {
  if (proxyTable.elementCount != static_cast<int>(model.elements.size()))
    return Error{"proxy mode: the proxy table has " + std::to_string(proxyTable.elementCount) +
                 " elements, the model " + std::to_string(model.elements.size())};
  if (!proxyTable.modelHash.empty()) {
    const std::string hash = modelGeometryHashString(model);
    if (hash != proxyTable.modelHash)
      return Error{"proxy mode: the proxy table is for geometry " + proxyTable.modelHash +
                   ", the model's is " + hash};
  }
  std::unique_ptr<ProxyRenderer> r(new ProxyRenderer(ctx, model));
  r->field_ = field;
  Result<GpuProxyTable> table = GpuProxyTable::upload(ctx, proxyTable);
  if (!table) return Error{"proxy mode: " + table.error()};
  r->table_ = std::move(*table);
  Result<std::unique_ptr<DepthPeeler>> peeler = DepthPeeler::create(ctx, model, peeling, &field);
  if (!peeler) return Error{"proxy mode: " + peeler.error()};
  r->peeler_ = std::move(*peeler);
  // Specialised to the forms of fitted baseline the table holds (shaders/proxy.glsl
  // proxyBaselineG): on top of the model's coordinate system and field kind
  // (modelSpecialisations); the lookup mode is added per kernel (kernelFor).
  uint32_t forms = 0;
  for (uint8_t b : proxyTable.baseline) {
    if (b == static_cast<uint8_t>(ProxyBaseline::Polynomial)) forms |= gpu::kSpecFormPolynomial;
    if (b == static_cast<uint8_t>(ProxyBaseline::Spline)) forms |= gpu::kSpecFormSpline;
    if (b == static_cast<uint8_t>(ProxyBaseline::XiChord)) forms |= gpu::kSpecFormXiChord;
    if (b == static_cast<uint8_t>(ProxyBaseline::Coordinates)) forms |= gpu::kSpecFormCoordinates;
  }
  for (uint8_t affine : proxyTable.affine)
    if (!affine) forms |= gpu::kSpecFormCurves;
  r->specialisations_ = r->peeler_->modelBuffers().specialisations;
  r->specialisations_.push_back({gpu::kSpecProxyBaselineForms, forms});
  uint32_t stationForms = 0;
  for (int e = 0; e < proxyTable.elementCount; ++e)
    stationForms |= proxyTable.stationsOf(e) > 0 ? gpu::kSpecStationsSpline : gpu::kSpecStationsExact;
  r->specialisations_.push_back({gpu::kSpecProxyStationForms, stationForms});
  // Samples whose curve ξ lies beyond the unit cube by more than the table's tolerance are
  // outside the element (shaders/proxy.comp integrateCurve).
  r->specialisations_.push_back(
      {gpu::kSpecProxyXiSlack,
       std::bit_cast<uint32_t>(static_cast<float>(std::max(proxyTable.tolerance, 1e-5)))});
  // The blend kernels now (the default lookup); the nearest ones when a frame asks for them.
  if (Result<const Kernels*> k = r->kernelsFor(gpu::kProxyLookupBlend, IntegralOptions{}.method);
      !k)
    return Error{k.error()};
  Result<SegmentWorkList> list = SegmentWorkList::create(ctx);
  if (!list) return Error{"proxy mode: " + list.error()};
  r->workList_ = std::move(*list);
  return r;
}

Result<const ProxyRenderer::Kernels*> ProxyRenderer::kernelsFor(uint32_t lookup,
                                                                IntegrationMethod method) {
  const int m = static_cast<int>(method);
  Kernels& kernels = kernels_[lookup][m];
  if (hasKernel_[lookup][m]) return &kernels;
  std::vector<Specialisation> specialisations = specialisations_;
  specialisations.push_back({gpu::kSpecIntegration, static_cast<uint32_t>(method)});
  const auto make = [&](const char* name, bool list) -> Result<ComputeKernel> {
    Result<ComputeKernel> k = ComputeKernel::create(ctx_, name, proxyBindings(list),
                                                    sizeof(gpu::ProxyPush), specialisations);
    if (!k) return Error{"proxy mode: " + k.error()};
    peeler_->modelBuffers().bindTo(k->resources());
    table_.bindTo(k->resources());
    return k;
  };
  if (!fallbacks_[m]) {
    Result<ComputeKernel> k = make("proxy_fallback", true);
    if (!k) return Error{k.error()};
    fallbacks_[m] = std::move(*k);
  }
  specialisations.push_back({gpu::kSpecProxyLookup, lookup});
  for (auto [name, kernel, list] : {std::tuple{"proxy", &kernels.perPixel, false},
                                    std::tuple{"proxy_list", &kernels.list, true}}) {
    Result<ComputeKernel> k = make(name, list);
    if (!k) return Error{k.error()};
    *kernel = std::move(*k);
  }
  kernels.fallback = &*fallbacks_[m];
  hasKernel_[lookup][m] = true;
  return &kernels;
}

Result<Image> ProxyRenderer::render(const Camera& camera, int width, int height,
                                    const TransferFunction& transferFunction,
                                    const ProxyOptions& options, ProxyStatistics* statistics) {
  const uint32_t lookup = options.lookup == ProxyLookupMode::Nearest ? gpu::kProxyLookupNearest
                                                                      : gpu::kProxyLookupBlend;
  Result<const Kernels*> kernels = kernelsFor(lookup, options.integral.method);
  if (!kernels) return Error{kernels.error()};
  const ComputeKernel& kernel = options.workList ? (*kernels)->list : (*kernels)->perPixel;
  Result<PeeledFrame> frame = preparePeeledFrame(ctx_, model_, field_, transferFunction,
                                                 options.integral, width, height,
                                                 gpu::kProxyCounterCount, kernel, frameBuffers_,
                                                 "proxy mode");
  if (!frame) return Error{frame.error()};

  gpu::ProxyPush push{};
  push.camera = toGpuCamera(camera, width, height);
  push.step = float(frame->steps.step);
  push.stepRatio = float(frame->steps.stepRatio);
  push.transferPointCount = gpu::uint(frame->transferFunction.points.size());
  push.lookupMode = lookup;  // also the kernel's specialisation
  push.facePoints = gpu::uint(table_.facePoints);
  push.controlPoints = gpu::uint(table_.controlPoints);
  push.clusterCount = table_.clusterCount;
  push.maxIterations = gpu::uint(options.maxIterations);
  push.residualTolerance = float(options.residualTolerance);
  push.xiSlack = float(options.xiSlack);
  push.baselineDegree = gpu::uint(table_.baselineDegree);
  push.baselineSpline = gpu::uint(table_.baselineSpline);
  std::unique_ptr<PeeledLayerConsumer> consumer;
  if (options.workList) {
    const ComputeKernel& fallback = *(*kernels)->fallback;
    frame->bindTo(fallback);
    const std::vector<SegmentListPass> passes = {
        {&kernel, &push, SegmentListKind::Segments},
        {&fallback, &push, SegmentListKind::Fallbacks}};
    if (Status s = workList_.prepare(ctx_, width, height, *frame, passes); !s)
      return Error{"proxy mode: " + s.error()};
    consumer = std::make_unique<SegmentListConsumer>(workList_, passes, push.camera,
                                                     frame->counters, gpu::kProxyCounterCount);
  } else {
    consumer = std::make_unique<PeeledLayerConsumer>(kernel, &push, width, height,
                                                     frame->counters, gpu::kProxyCounterCount);
  }
  Result<PeelStatistics> peel = peeler_->peel(camera, width, height, *consumer);
  if (!peel) return Error{"proxy mode: " + peel.error()};

  if (const int64_t cut = consumer->total(gpu::kCounterWalksCutShort); cut > 0)
    return Error{walksCutShortMessage("proxy", cut)};
  Image image = frame->readImage(width, height, options.background);
  if (statistics) {
    statistics->peel = *peel;
    statistics->samples = consumer->total(gpu::kCounterSamples);
    statistics->segments = consumer->total(gpu::kCounterSegments);
    statistics->fallbackSegments = consumer->total(gpu::kCounterFallbackSegments);
    statistics->newtonFailures = consumer->total(gpu::kCounterFailures);
    statistics->newtonIterations = consumer->total(gpu::kCounterNewtonIterations);
    statistics->peelMs = peel->peelMs();
    statistics->integrateMs = peel->consumerMs();
  }
  return image;
}

}  // namespace xiray
