#include "runtime/pipeline_cache.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

#include <zlib.h>

#include "formats/atomic_file.h"
#include "runtime/vulkan_context.h"

namespace xiray {

namespace {

constexpr char kMagic[8] = {'X', 'I', 'R', 'A', 'Y', 'P', 'C', '1'};
constexpr size_t kPrefix = sizeof(kMagic) + sizeof(uint64_t) + sizeof(uint32_t);

uint32_t crcOf(std::span<const uint8_t> data) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed large buffers in pieces.
  for (size_t at = 0; at < data.size();) {
    const size_t n = std::min<size_t>(data.size() - at, 1u << 30);
    crc = crc32(crc, data.data() + at, static_cast<uInt>(n));
    at += n;
  }
  return static_cast<uint32_t>(crc);
}

template <typename T>
T readLittle(const uint8_t* p) {
  T v = 0;
  for (size_t i = 0; i < sizeof(T); ++i) v |= T(p[i]) << (8 * i);
  return v;
}

template <typename T>
void appendLittle(std::vector<uint8_t>& out, T v) {
  for (size_t i = 0; i < sizeof(T); ++i) out.push_back(uint8_t(v >> (8 * i)));
}

std::string hex(uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "%08x", v);
  return text;
}

/// The driver data inside file contents, or why there is none.
Result<std::vector<uint8_t>> decode(const std::vector<uint8_t>& file) {
  if (file.size() < kPrefix || std::memcmp(file.data(), kMagic, sizeof kMagic) != 0)
    return Error{"not an xiray pipeline cache (expected the signature XIRAYPC1)"};
  const uint64_t size = readLittle<uint64_t>(file.data() + sizeof kMagic);
  const uint32_t crc = readLittle<uint32_t>(file.data() + sizeof kMagic + sizeof(uint64_t));
  if (size != file.size() - kPrefix)
    return Error{"truncated: the header announces " + std::to_string(size) + " bytes of data, " +
                 "found " + std::to_string(file.size() - kPrefix)};
  std::vector<uint8_t> data(file.begin() + kPrefix, file.end());
  if (const uint32_t found = crcOf(data); found != crc)
    return Error{"damaged: stored crc32 0x" + hex(crc) + ", computed 0x" + hex(found)};
  return data;
}

}  // namespace

std::filesystem::path defaultPipelineCachePath(const VkPhysicalDeviceProperties& properties) {
  std::filesystem::path folder;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    folder = std::filesystem::path(xdg) / "xiray";
  else if (const char* home = std::getenv("HOME"); home && *home)
    folder = std::filesystem::path(home) / ".cache" / "xiray";
  else
    return {};
  std::string uuid;
  for (uint8_t b : properties.pipelineCacheUUID) {
    char two[3];
    std::snprintf(two, sizeof two, "%02x", b);
    uuid += two;
  }
  return folder / ("pipelines-" + hex(properties.vendorID) + "-" + hex(properties.deviceID) + "-" +
                   hex(properties.driverVersion) + "-" + uuid + ".bin");
}

std::string pipelineCacheMismatch(std::span<const uint8_t> data,
                                  const VkPhysicalDeviceProperties& properties) {
  // VkPipelineCacheHeaderVersionOne: headerSize, headerVersion, vendorID, deviceID (uint32
  // each), then the 16-byte pipelineCacheUUID.
  constexpr size_t kHeader = 16 + VK_UUID_SIZE;
  if (data.size() < kHeader)
    return "expected a Vulkan pipeline cache header of " + std::to_string(kHeader) +
           " bytes, found " + std::to_string(data.size());
  const uint32_t headerSize = readLittle<uint32_t>(data.data());
  const uint32_t version = readLittle<uint32_t>(data.data() + 4);
  const uint32_t vendor = readLittle<uint32_t>(data.data() + 8);
  const uint32_t device = readLittle<uint32_t>(data.data() + 12);
  if (headerSize < kHeader || headerSize > data.size() ||
      version != VK_PIPELINE_CACHE_HEADER_VERSION_ONE)
    return "expected header version 1 of at least " + std::to_string(kHeader) +
           " bytes, found version " + std::to_string(version) + " of " +
           std::to_string(headerSize);
  if (vendor != properties.vendorID || device != properties.deviceID ||
      std::memcmp(data.data() + 16, properties.pipelineCacheUUID, VK_UUID_SIZE) != 0)
    return "made by another device or driver (vendor 0x" + hex(vendor) + ", device 0x" +
           hex(device) + "; this one is vendor 0x" + hex(properties.vendorID) + ", device 0x" +
           hex(properties.deviceID) + " with another cache UUID)";
  return {};
}

std::vector<uint8_t> encodePipelineCacheFile(std::span<const uint8_t> data) {
  std::vector<uint8_t> out(kMagic, kMagic + sizeof kMagic);
  appendLittle<uint64_t>(out, data.size());
  appendLittle<uint32_t>(out, crcOf(data));
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

Result<PipelineCache> PipelineCache::open(VkDevice device,
                                          const VkPhysicalDeviceProperties& properties,
                                          std::filesystem::path path) {
  PipelineCache c;
  c.device_ = device;
  c.path_ = std::move(path);
  std::vector<uint8_t> seed;
  if (c.path_.empty()) {
    c.note_ = "in memory only";
  } else if (std::error_code ec; !std::filesystem::exists(c.path_, ec)) {
    c.note_ = "no file yet at " + c.path_.string();
  } else {
    std::ifstream in(c.path_, std::ios::binary);
    std::vector<uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Result<std::vector<uint8_t>> data =
        in.bad() ? Result<std::vector<uint8_t>>(Error{"cannot be read"}) : decode(file);
    std::string why = data ? pipelineCacheMismatch(*data, properties) : data.error();
    if (why.empty()) {
      seed = std::move(*data);
      c.note_ = "loaded " + std::to_string(seed.size()) + " bytes from " + c.path_.string();
    } else {
      c.note_ = "ignored pipeline cache '" + c.path_.string() + "': " + why +
                "; it is rebuilt (safe to delete)";
      c.warning_ = true;
    }
  }
  auto info = vkStruct<VkPipelineCacheCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO);
  info.initialDataSize = seed.size();
  info.pInitialData = seed.empty() ? nullptr : seed.data();
  VkResult r = vkCreatePipelineCache(device, &info, nullptr, &c.cache_);
  if (r != VK_SUCCESS && !seed.empty()) {
    // The driver refused data that passed our checks: start empty rather than fail.
    c.note_ = "ignored pipeline cache '" + c.path_.string() + "': the driver refused it (" +
              describeVkResult(r) + "); it is rebuilt";
    c.warning_ = true;
    seed.clear();
    info.initialDataSize = 0;
    info.pInitialData = nullptr;
    r = vkCreatePipelineCache(device, &info, nullptr, &c.cache_);
  }
  if (Status s = vkCheck(r, "vkCreatePipelineCache"); !s) return Error{s.error()};
  c.loaded_ = std::move(seed);
  return c;
}

Status PipelineCache::save() const {
  if (path_.empty() || !cache_) return Ok{};
  size_t size = 0;
  if (Status s = vkCheck(vkGetPipelineCacheData(device_, cache_, &size, nullptr),
                         "vkGetPipelineCacheData");
      !s)
    return s;
  std::vector<uint8_t> data(size);
  if (Status s = vkCheck(vkGetPipelineCacheData(device_, cache_, &size, data.data()),
                         "vkGetPipelineCacheData");
      !s)
    return s;
  data.resize(size);
  if (data == loaded_ && !warning_) return Ok{};
  std::error_code ec;
  std::filesystem::create_directories(path_.parent_path(), ec);
  if (ec)
    return Error{"pipeline cache '" + path_.string() + "': cannot create its folder: " +
                 ec.message()};
  const std::vector<uint8_t> file = encodePipelineCacheFile(data);
  return writeFileAtomically(path_, std::string(file.begin(), file.end()));
}

PipelineCache::~PipelineCache() { release(); }

PipelineCache::PipelineCache(PipelineCache&& o) noexcept { *this = std::move(o); }

PipelineCache& PipelineCache::operator=(PipelineCache&& o) noexcept {
  if (this != &o) {
    release();
    device_ = o.device_;
    cache_ = o.cache_;
    path_ = std::move(o.path_);
    loaded_ = std::move(o.loaded_);
    note_ = std::move(o.note_);
    warning_ = o.warning_;
    o.cache_ = VK_NULL_HANDLE;
  }
  return *this;
}

void PipelineCache::release() {
  if (cache_) vkDestroyPipelineCache(device_, cache_, nullptr);
  cache_ = VK_NULL_HANDLE;
}

}  // namespace xiray
