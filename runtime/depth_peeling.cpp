#include "runtime/depth_peeling.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "core/faces.h"
#include "runtime/shader_library.h"

namespace xiray {

namespace {

constexpr VkFormat kIdsFormat = VK_FORMAT_R32G32_UINT;
constexpr VkFormat kXiSFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
// Bytes per fragment in the two arrays (shaders/shared/peel.h).
constexpr VkDeviceSize kFragmentXiSBytes = 16, kLinkBytes = 8, kOrderBytes = 4;

gpu::vec4 vec4Of(const Eigen::Vector3d& v, double w) {
  return {float(v[0]), float(v[1]), float(v[2]), float(w)};
}

void fullBarrier(VkCommandBuffer cmd) {
  memoryBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_WRITE_BIT,
                VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
                VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT);
}

// The camera frame of Camera::rayAt (core/camera.cpp).
struct CameraFrame {
  Eigen::Vector3d forward, right, up;
};
CameraFrame frameOf(const Camera& camera) {
  CameraFrame f;
  f.forward = camera.forward();
  f.right = f.forward.cross(camera.up).normalized();
  f.up = f.right.cross(f.forward);
  return f;
}

// clip = P·V·x such that pixel centres land where Camera::ray puts them (Vulkan: NDC y down).
Eigen::Matrix4d clipFromWorld(const Camera& camera, int width, int height, double nearS,
                              double farS) {
  const CameraFrame f = frameOf(camera);
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.block<1, 3>(0, 0) = f.right.transpose();
  view.block<1, 3>(1, 0) = f.up.transpose();
  view.block<1, 3>(2, 0) = f.forward.transpose();
  view.block<3, 1>(0, 3) = -(view.block<3, 3>(0, 0) * camera.eye);
  const double aspect = double(width) / height;
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  if (camera.orthographic) {
    const double half = 0.5 * camera.viewHeight;
    proj(0, 0) = 1.0 / (half * aspect);
    proj(1, 1) = -1.0 / half;
    proj(2, 2) = 1.0 / (farS - nearS);
    proj(2, 3) = -nearS / (farS - nearS);
    proj(3, 3) = 1.0;
  } else {
    const double t = std::tan(0.5 * camera.fovYDegrees * std::numbers::pi / 180.0);
    proj(0, 0) = 1.0 / (t * aspect);
    proj(1, 1) = -1.0 / t;
    proj(2, 2) = farS / (farS - nearS);
    proj(2, 3) = -nearS * farS / (farS - nearS);
    proj(3, 2) = 1.0;
  }
  return proj * view;
}

// The gather pass: one subpass without attachments (the fragment lists are its output).
Result<VkRenderPass> createGatherPass(VkDevice device) {
  VkSubpassDescription subpass{};
  subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  auto info = vkStruct<VkRenderPassCreateInfo>(VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO);
  info.subpassCount = 1;
  info.pSubpasses = &subpass;
  VkRenderPass pass = VK_NULL_HANDLE;
  if (Status s = vkCheck(vkCreateRenderPass(device, &info, nullptr, &pass), "vkCreateRenderPass");
      !s)
    return Error{s.error()};
  return pass;
}

Result<VkPipeline> createGatherPipeline(const VulkanContext& ctx, VkRenderPass pass,
                                        VkPipelineLayout layout) {
  const char* fragmentShader = "peel_frag";
  Result<VkShaderModule> vert = createShaderModule(ctx, "peel_vert");
  if (!vert) return Error{vert.error()};
  Result<VkShaderModule> frag = createShaderModule(ctx, fragmentShader);
  if (!frag) {
    vkDestroyShaderModule(ctx.device(), *vert, nullptr);
    return Error{frag.error()};
  }
  std::array<VkPipelineShaderStageCreateInfo, 2> stages;
  for (auto& s : stages)
    s = vkStruct<VkPipelineShaderStageCreateInfo>(
        VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO);
  stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
  stages[0].module = *vert;
  stages[0].pName = "main";
  stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
  stages[1].module = *frag;
  stages[1].pName = "main";

  const VkVertexInputBindingDescription binding{0, sizeof(gpu::PeelVertex),
                                                VK_VERTEX_INPUT_RATE_VERTEX};
  const VkVertexInputAttributeDescription attributes[] = {
      {0, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(gpu::PeelVertex, x)},
      {1, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(gpu::PeelVertex, xi0)},
      {2, 0, VK_FORMAT_R32G32_UINT, offsetof(gpu::PeelVertex, element)}};
  auto vertexInput = vkStruct<VkPipelineVertexInputStateCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO);
  vertexInput.vertexBindingDescriptionCount = 1;
  vertexInput.pVertexBindingDescriptions = &binding;
  vertexInput.vertexAttributeDescriptionCount = 3;
  vertexInput.pVertexAttributeDescriptions = attributes;
  auto assembly = vkStruct<VkPipelineInputAssemblyStateCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO);
  assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  auto viewport = vkStruct<VkPipelineViewportStateCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO);
  viewport.viewportCount = 1;
  viewport.scissorCount = 1;
  auto raster = vkStruct<VkPipelineRasterizationStateCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO);
  raster.polygonMode = VK_POLYGON_MODE_FILL;
  raster.cullMode = VK_CULL_MODE_NONE;  // both facings: entries and exits
  // core/faces.h winds triangles counter-clockwise seen from outside; with the y-flipped
  // projection that is VK_FRONT_FACE_COUNTER_CLOCKWISE, so gl_FrontFacing = entry.
  raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  raster.lineWidth = 1.0f;
  auto multisample = vkStruct<VkPipelineMultisampleStateCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO);
  multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  // No depth test and no colour: every fragment is shaded once and appended to its list.
  auto depth = vkStruct<VkPipelineDepthStencilStateCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO);
  auto blend = vkStruct<VkPipelineColorBlendStateCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO);
  const VkDynamicState dynamicStates[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  auto dynamic = vkStruct<VkPipelineDynamicStateCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO);
  dynamic.dynamicStateCount = 2;
  dynamic.pDynamicStates = dynamicStates;

  auto info = vkStruct<VkGraphicsPipelineCreateInfo>(
      VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO);
  info.stageCount = 2;
  info.pStages = stages.data();
  info.pVertexInputState = &vertexInput;
  info.pInputAssemblyState = &assembly;
  info.pViewportState = &viewport;
  info.pRasterizationState = &raster;
  info.pMultisampleState = &multisample;
  info.pDepthStencilState = &depth;
  info.pColorBlendState = &blend;
  info.pDynamicState = &dynamic;
  info.layout = layout;
  info.renderPass = pass;
  VkPipeline pipeline = VK_NULL_HANDLE;
  const VkResult r =
      vkCreateGraphicsPipelines(ctx.device(), ctx.pipelineCache(), 1, &info, nullptr, &pipeline);
  vkDestroyShaderModule(ctx.device(), *vert, nullptr);
  vkDestroyShaderModule(ctx.device(), *frag, nullptr);
  if (Status s = vkCheck(r, std::string("vkCreateGraphicsPipelines ") + fragmentShader); !s)
    return Error{s.error()};
  return pipeline;
}

}  // namespace

double PeelStatistics::peelMs() const {
  double t = gatherMs + sortMs;
  for (double ms : selectMs) t += ms;
  return t;
}

double PeelStatistics::consumerMs() const {
  double t = 0.0;
  for (double ms : consumeMs) t += ms;
  return t;
}

gpu::GpuCamera toGpuCamera(const Camera& camera, int width, int height) {
  const CameraFrame f = frameOf(camera);
  gpu::GpuCamera c;
  c.eye = vec4Of(camera.eye, camera.orthographic ? 1.0 : 0.0);
  c.forward = vec4Of(f.forward, std::tan(0.5 * camera.fovYDegrees * std::numbers::pi / 180.0));
  c.right = vec4Of(f.right, double(width) / height);
  c.up = vec4Of(f.up, camera.viewHeight);
  c.size = {gpu::uint(width), gpu::uint(height), 0, 0};
  return c;
}

// The full-screen images of one size, their framebuffers.
struct DepthPeeler::Targets {
  int width = 0, height = 0;
  GpuImage ids, xiS;
  GpuBuffer heads, counters;
  VkFramebuffer gather = VK_NULL_HANDLE;
};

DepthPeeler::DepthPeeler(const VulkanContext& ctx) : ctx_(ctx) {}

int automaticTessellation(int faces) {
  const double perFace = double(kTessellationTriangleBudget) / (2.0 * std::max(faces, 1));
  return std::clamp(1 + int(std::floor(std::sqrt(perFace))), 17, 33);
}

Result<std::unique_ptr<DepthPeeler>> DepthPeeler::create(const VulkanContext& ctx,
                                                         const Model& model,
                                                         const DepthPeelingOptions& options,
                                                         const ScalarFieldRef* field) {
  if (options.tessellation < 2 && options.tessellation != 0)
    return Error{"depth peeling: expected tessellation >= 2 (or 0: automatic), found " +
                 std::to_string(options.tessellation)};
  if (model.elements.empty())
    return Error{"depth peeling, model '" + model.name + "': expected elements, found none"};
  if (!ctx.hasFragmentStores())
    return Error{"depth peeling: the Vulkan device " + ctx.deviceName() +
                 " lacks fragmentStoresAndAtomics (the gather pass writes fragment lists)"};
  std::unique_ptr<DepthPeeler> p(new DepthPeeler(ctx));
  p->options_ = options;
  p->bounds_ = model.bounds();
  p->epsilon_ = options.relativeEpsilon * p->bounds_.diagonal();
  p->elementCount_ = int(model.elements.size());

  Result<GpuModelData> data = packModel(model, field);
  if (!data) return Error{data.error()};
  Result<GpuModelBuffers> buffers = GpuModelBuffers::upload(ctx, *data, false);
  if (!buffers) return Error{buffers.error()};
  p->model_ = std::move(*buffers);

  if (p->options_.tessellation == 0)
    p->options_.tessellation = automaticTessellation(6 * p->elementCount_);
  const int n = p->options_.tessellation;
  FaceMesh mesh = tessellateFaces(model, n);
  if (options.inflateBoundary) p->inflation_ = inflateBoundaryFaces(model, n, mesh);
  std::vector<gpu::PeelVertex> vertices;
  vertices.reserve(mesh.vertices.size());
  for (const FaceVertex& v : mesh.vertices)
    vertices.push_back({float(v.xWorld[0]), float(v.xWorld[1]), float(v.xWorld[2]),
                        float(v.xi[0]), float(v.xi[1]), float(v.xi[2]), gpu::uint(v.element),
                        gpu::uint(v.face) | (v.boundary ? gpu::kPeelBoundaryBit : 0u)});
  Result<GpuBuffer> vb = GpuBuffer::fromSpan(ctx, std::span<const gpu::PeelVertex>(vertices),
                                             VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
  Result<GpuBuffer> ib = GpuBuffer::fromSpan(ctx, std::span<const uint32_t>(mesh.indices),
                                             VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
  if (!vb) return Error{vb.error()};
  if (!ib) return Error{ib.error()};
  p->vertices_ = std::move(*vb);
  p->indices_ = std::move(*ib);
  p->vertexCount_ = int(vertices.size());
  p->indexCount_ = int(mesh.indices.size());
  if (Status s = p->createPipelines(); !s) return Error{"depth peeling: " + s.error()};
  return p;
}

Status DepthPeeler::createPipelines() {
  const ResourceBinding gatherBindings[] = {
      {gpu::kBindingPeelHeads, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingPeelFragmentXiS, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingPeelLinks, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingPeelCounters, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}};
  Result<PipelineResources> r = PipelineResources::create(
      ctx_, gatherBindings, sizeof(gpu::PeelPush),
      VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT);
  if (!r) return Error{r.error()};
  resources_ = std::move(*r);
  Result<VkRenderPass> pass = createGatherPass(ctx_.device());
  if (!pass) return Error{pass.error()};
  gatherPass_ = *pass;
  Result<VkPipeline> pipeline = createGatherPipeline(ctx_, gatherPass_, resources_.layout());
  if (!pipeline) return Error{pipeline.error()};
  gatherPipeline_ = *pipeline;
  const ResourceBinding sortBindings[] = {
      {gpu::kBindingPeelHeads, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingPeelFragmentXiS, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingPeelLinks, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingPeelOrder, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}};
  Result<ComputeKernel> sort =
      ComputeKernel::create(ctx_, "peel_sort", sortBindings, sizeof(gpu::PeelPush));
  if (!sort) return Error{sort.error()};
  sort_ = std::move(*sort);
  Result<ComputeKernel> select =
      ComputeKernel::create(ctx_, "peel_select", kPeelSelectBindings, sizeof(gpu::PeelPush));
  if (!select) return Error{select.error()};
  select_ = std::move(*select);
  Result<GpuTimestamps> t = GpuTimestamps::create(ctx_, 3);
  if (!t) return Error{t.error()};
  timestamps_ = std::move(*t);
  return Ok{};
}

DepthPeeler::~DepthPeeler() {
  VkDevice d = ctx_.device();
  vkDeviceWaitIdle(d);
  destroyTargets();
  if (gatherPipeline_) vkDestroyPipeline(d, gatherPipeline_, nullptr);
  if (gatherPass_) vkDestroyRenderPass(d, gatherPass_, nullptr);
}

void DepthPeeler::destroyTargets() {
  if (!targets_) return;
  if (targets_->gather) vkDestroyFramebuffer(ctx_.device(), targets_->gather, nullptr);
  targets_.reset();
}

std::array<const PipelineResources*, 3> DepthPeeler::peelPasses() const {
  return {&resources_, &sort_.resources(), &select_.resources()};
}

Status DepthPeeler::ensureTargets(int width, int height) {
  if (targets_ && targets_->width == width && targets_->height == height) return Ok{};
  destroyTargets();
  auto t = std::make_unique<Targets>();
  t->width = width;
  t->height = height;
  const VkImageUsageFlags usage = VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT |
                                  VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  for (auto [image, format] : {std::pair{&t->ids, kIdsFormat}, std::pair{&t->xiS, kXiSFormat}}) {
    Result<GpuImage> im = GpuImage::create2D(ctx_, uint32_t(width), uint32_t(height), format,
                                             usage, VK_IMAGE_ASPECT_COLOR_BIT);
    if (!im) return Error{"depth peeling targets: " + im.error()};
    *image = std::move(*im);
  }
  const VkBufferUsageFlags buffers =
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  Result<GpuBuffer> heads = GpuBuffer::create(ctx_, VkDeviceSize(width) * height * 4, buffers);
  if (!heads) return Error{"depth peeling targets: " + heads.error()};
  t->heads = std::move(*heads);
  Result<GpuBuffer> counters = GpuBuffer::create(ctx_, gpu::kPeelCounterCount * 4, buffers);
  if (!counters) return Error{"depth peeling targets: " + counters.error()};
  t->counters = std::move(*counters);
  auto info = vkStruct<VkFramebufferCreateInfo>(VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO);
  info.renderPass = gatherPass_;
  info.width = uint32_t(width);
  info.height = uint32_t(height);
  info.layers = 1;
  if (Status s = vkCheck(vkCreateFramebuffer(ctx_.device(), &info, nullptr, &t->gather),
                         "vkCreateFramebuffer");
      !s)
    return s;
  Status s = ctx_.submitAndWait([&](VkCommandBuffer cmd) {
    for (GpuImage* im : {&t->ids, &t->xiS})
      im->transition(cmd, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL);
  });
  if (!s) return s;
  for (const PipelineResources* r : peelPasses()) r->setBuffer(gpu::kBindingPeelHeads, t->heads);
  resources_.setBuffer(gpu::kBindingPeelCounters, t->counters);
  select_.resources().setBuffer(gpu::kBindingPeelCounters, t->counters);
  select_.resources().setStorageImage(gpu::kBindingLayerIds, t->ids);
  select_.resources().setStorageImage(gpu::kBindingLayerXiS, t->xiS);
  targets_ = std::move(t);
  return Ok{};
}

Status DepthPeeler::ensureCapacity(uint64_t fragments) {
  if (fragments <= capacity_) return Ok{};
  const uint64_t limit = ctx_.properties().limits.maxStorageBufferRange / kFragmentXiSBytes;
  if (fragments > limit)
    return Error{"depth peeling: the view has " + std::to_string(fragments) +
                 " fragments of element faces, the device holds at most " +
                 std::to_string(limit) +
                 " (maxStorageBufferRange / 16 bytes); render a smaller image"};
  // Room to spare, so that a view turning a little does not gather twice.
  const uint64_t capacity = std::min(limit, fragments + fragments / 4 + 1024);
  const VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  // The old arrays first: on lavapipe device memory is host memory.
  fragmentXiS_ = GpuBuffer();
  links_ = GpuBuffer();
  order_ = GpuBuffer();
  capacity_ = 0;
  Result<GpuBuffer> xiS = GpuBuffer::create(ctx_, capacity * kFragmentXiSBytes, usage);
  if (!xiS) return Error{"depth peeling, fragment arrays: " + xiS.error()};
  Result<GpuBuffer> links = GpuBuffer::create(ctx_, capacity * kLinkBytes, usage);
  if (!links) return Error{"depth peeling, fragment arrays: " + links.error()};
  Result<GpuBuffer> order = GpuBuffer::create(ctx_, capacity * kOrderBytes, usage);
  if (!order) return Error{"depth peeling, fragment arrays: " + order.error()};
  fragmentXiS_ = std::move(*xiS);
  links_ = std::move(*links);
  order_ = std::move(*order);
  capacity_ = capacity;
  for (const PipelineResources* r : peelPasses()) {
    r->setBuffer(gpu::kBindingPeelFragmentXiS, fragmentXiS_);
    r->setBuffer(gpu::kBindingPeelLinks, links_);
  }
  sort_.resources().setBuffer(gpu::kBindingPeelOrder, order_);
  select_.resources().setBuffer(gpu::kBindingPeelOrder, order_);
  return Ok{};
}

Result<PeelStatistics> DepthPeeler::peel(const Camera& camera, int width, int height,
                                         LayerConsumer& consumer) {
  if (width <= 0 || height <= 0 || !camera.valid())
    return Error{"depth peeling: expected a valid camera and a positive image size, found " +
                 std::to_string(width) + "x" + std::to_string(height)};
  if (Status s = ensureTargets(width, height); !s) return Error{s.error()};
  Targets& t = *targets_;

  // Far distance: every point of the model's box is nearer than this.
  const double farS = (bounds_.centre() - camera.eye).norm() + bounds_.diagonal();
  const double nearS = camera.orthographic ? 0.0 : 1e-4 * farS;
  const Eigen::Matrix4d clip = clipFromWorld(camera, width, height, nearS, farS);
  gpu::PeelPush push{};
  for (int c = 0; c < 4; ++c)
    push.clipFromWorld[c] = {float(clip(0, c)), float(clip(1, c)), float(clip(2, c)),
                             float(clip(3, c))};
  push.eye = vec4Of(camera.eye, camera.orthographic ? 1.0 : 0.0);
  push.forward = vec4Of(camera.forward(), 1.0 / farS);
  push.epsilon = float(epsilon_);
  push.elementCount = gpu::uint(elementCount_);

  push.width = gpu::uint(width);
  push.height = gpu::uint(height);
  push.maxLayers = gpu::uint(options_.maxLayers);

  PeelStatistics stats;
  // Gather every fragment into its pixel's list; when the arrays were too small (the count
  // includes the fragments that did not fit), grow them and gather again.
  auto* counters = static_cast<const uint32_t*>(t.counters.mapped());
  const uint64_t expected = std::max<uint64_t>(lastFragments_, uint64_t(width) * height * 2);
  if (Status s = ensureCapacity(expected); !s) return Error{s.error()};
  for (stats.gathers = 1;; ++stats.gathers) {
    push.capacity = gpu::uint(std::min<uint64_t>(capacity_, 0xffffffffu));
    Status s = ctx_.submitAndWait([&](VkCommandBuffer cmd) {
      timestamps_.reset(cmd);
      vkCmdFillBuffer(cmd, t.heads.handle(), 0, VK_WHOLE_SIZE, gpu::kPeelEnd);
      vkCmdFillBuffer(cmd, t.counters.handle(), 0, VK_WHOLE_SIZE, 0u);
      fullBarrier(cmd);
      timestamps_.begin(cmd, "gather");
      auto begin = vkStruct<VkRenderPassBeginInfo>(VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO);
      begin.renderPass = gatherPass_;
      begin.framebuffer = t.gather;
      begin.renderArea = {{0, 0}, {uint32_t(width), uint32_t(height)}};
      vkCmdBeginRenderPass(cmd, &begin, VK_SUBPASS_CONTENTS_INLINE);
      vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, gatherPipeline_);
      resources_.bind(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, &push);
      const VkViewport viewport{0.0f, 0.0f, float(width), float(height), 0.0f, 1.0f};
      vkCmdSetViewport(cmd, 0, 1, &viewport);
      vkCmdSetScissor(cmd, 0, 1, &begin.renderArea);
      const VkDeviceSize offset = 0;
      const VkBuffer vb = vertices_.handle();
      vkCmdBindVertexBuffers(cmd, 0, 1, &vb, &offset);
      vkCmdBindIndexBuffer(cmd, indices_.handle(), 0, VK_INDEX_TYPE_UINT32);
      vkCmdDrawIndexed(cmd, uint32_t(indexCount_), 1, 0, 0, 0);
      vkCmdEndRenderPass(cmd);
      timestamps_.end(cmd);
      fullBarrier(cmd);
    });
    if (!s) return Error{"depth peeling, gather: " + s.error()};
    stats.fragments = counters[gpu::kPeelCounterFragments];
    Result<std::vector<PassTiming>> timings = timestamps_.read();
    if (!timings) return Error{timings.error()};
    stats.gatherMs = (*timings)[0].milliseconds;
    if (stats.fragments <= capacity_) break;
    if (stats.gathers == 2)  // cannot happen: the second pass had room for the first's count
      return Error{"depth peeling: the fragment count changed between two gathers"};
    if (Status g = ensureCapacity(stats.fragments); !g) return Error{g.error()};
  }
  lastFragments_ = stats.fragments;

  const PeelLayerImages images{t.ids, t.xiS};
  const uint32_t g = gpu::kPeelWorkgroupSize;
  for (int layer = 0; layer < options_.maxLayers; ++layer) {
    push.layer = gpu::uint(layer);
    Status s = ctx_.submitAndWait([&](VkCommandBuffer cmd) {
      timestamps_.reset(cmd);
      vkCmdFillBuffer(cmd, t.counters.handle(), gpu::kPeelCounterLayerPixels * 4, 4, 0u);
      if (layer == 0) {  // chain the fragments in layer order
        timestamps_.begin(cmd, "sort");
        sort_.record(cmd, &push, (uint32_t(width) + g - 1) / g, (uint32_t(height) + g - 1) / g);
        timestamps_.end(cmd);
      }
      fullBarrier(cmd);
      timestamps_.begin(cmd, "select");
      select_.record(cmd, &push, (uint32_t(width) + g - 1) / g, (uint32_t(height) + g - 1) / g);
      timestamps_.end(cmd);
      fullBarrier(cmd);
      timestamps_.begin(cmd, "consume");
      consumer.record(cmd, images, layer);
      timestamps_.end(cmd);
      fullBarrier(cmd);
    });
    if (!s) return Error{"depth peeling, layer " + std::to_string(layer) + ": " + s.error()};
    const uint64_t pixels = counters[gpu::kPeelCounterLayerPixels];
    Result<std::vector<PassTiming>> timings = timestamps_.read();
    if (!timings) return Error{timings.error()};
    const size_t first = layer == 0 ? 1 : 0;  // the sort's timing comes first in layer 0
    if (layer == 0) stats.sortMs = (*timings)[0].milliseconds;
    if (pixels == 0) break;  // the layer is empty: every ray has left the model
    stats.layers = layer + 1;
    stats.pixelsPerLayer.push_back(pixels);
    stats.selectMs.push_back((*timings)[first].milliseconds);
    stats.consumeMs.push_back((*timings)[first + 1].milliseconds);
    if (!consumer.wantsMore()) break;
  }
  return stats;
}

Result<std::unique_ptr<LayerRecorder>> LayerRecorder::create(const VulkanContext& ctx,
                                                             const DepthPeeler& peeler,
                                                             const Camera& camera, int width,
                                                             int height, int maxLayersPerPixel) {
  std::unique_ptr<LayerRecorder> r(new LayerRecorder());
  std::vector<ResourceBinding> bindings = elementBindings(false);
  bindings.push_back({gpu::kBindingLayerIds, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE});
  bindings.push_back({gpu::kBindingLayerXiS, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE});
  bindings.push_back({gpu::kBindingLayerRecords, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
  bindings.push_back({gpu::kBindingLayerCounts, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
  Result<ComputeKernel> k = ComputeKernel::create(ctx, "peel_record", bindings, sizeof(gpu::ConsumePush));
  if (!k) return Error{k.error()};
  r->kernel_ = std::move(*k);
  const size_t pixels = size_t(width) * height;
  const uint64_t bytes = uint64_t(pixels) * maxLayersPerPixel * sizeof(gpu::LayerRecord);
  if (bytes > ctx.properties().limits.maxStorageBufferRange)
    return Error{"layer recorder: " + std::to_string(width) + "x" + std::to_string(height) +
                 " pixels x " + std::to_string(maxLayersPerPixel) + " layers need " +
                 std::to_string(bytes >> 20) + " MiB of records, more than the device's " +
                 "maxStorageBufferRange (" +
                 std::to_string(ctx.properties().limits.maxStorageBufferRange >> 20) +
                 " MiB); record fewer layers or pixels"};
  Result<GpuBuffer> records = GpuBuffer::create(
      ctx, pixels * maxLayersPerPixel * sizeof(gpu::LayerRecord), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  Result<GpuBuffer> counts =
      GpuBuffer::create(ctx, pixels * sizeof(uint32_t), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  if (!records) return Error{records.error()};
  if (!counts) return Error{counts.error()};
  r->records_ = std::move(*records);
  r->counts_ = std::move(*counts);
  peeler.modelBuffers().bindTo(r->kernel_.resources());
  r->kernel_.resources().setBuffer(gpu::kBindingLayerRecords, r->records_);
  r->kernel_.resources().setBuffer(gpu::kBindingLayerCounts, r->counts_);
  r->push_.camera = toGpuCamera(camera, width, height);
  r->push_.maxLayers = gpu::uint(maxLayersPerPixel);
  r->width_ = width;
  r->height_ = height;
  r->maxLayers_ = maxLayersPerPixel;
  return r;
}

void LayerRecorder::record(VkCommandBuffer cmd, const PeelLayerImages& images, int layer) {
  // The images live as long as the peeler's targets: rebinding per layer is cheap and keeps
  // this consumer valid across peels of different sizes.
  kernel_.resources().setStorageImage(gpu::kBindingLayerIds, images.ids);
  kernel_.resources().setStorageImage(gpu::kBindingLayerXiS, images.xiS);
  push_.layer = gpu::uint(layer);
  const uint32_t g = gpu::kPeelWorkgroupSize;
  kernel_.record(cmd, &push_, (uint32_t(width_) + g - 1) / g, (uint32_t(height_) + g - 1) / g);
}

std::vector<std::vector<gpu::LayerRecord>> LayerRecorder::lists() const {
  const std::vector<uint32_t> counts = counts_.read<uint32_t>();
  const auto* records = static_cast<const gpu::LayerRecord*>(records_.mapped());
  std::vector<std::vector<gpu::LayerRecord>> out(size_t(width_) * height_);
  for (size_t p = 0; p < out.size(); ++p)
    out[p].assign(records + p * maxLayers_, records + p * maxLayers_ + counts[p]);
  return out;
}

}  // namespace xiray
