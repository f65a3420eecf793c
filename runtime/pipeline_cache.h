#pragma once
/// The persisted VkPipelineCache: what the driver compiled in one run is handed back to it in
/// the next, so shaders compile once per device and driver, not once per run. One file per
/// device and driver ("pipelines-VENDOR-DEVICE-DRIVER-UUID.bin") in the user's cache folder
/// ($XDG_CACHE_HOME/xiray, else ~/.cache/xiray), or where XIRAY_PIPELINE_CACHE points
/// (XIRAY_PIPELINE_CACHE=off: no file). The file is safe to delete.
///
/// File layout (little-endian): "XIRAYPC1", the byte count of the driver's data (uint64), its
/// crc32 (uint32), then the data, which begins with Vulkan's VkPipelineCacheHeaderVersionOne.
/// A file that is truncated, fails its checksum, or was made by another device or driver is
/// ignored with a warning (note()), never handed to the driver, and rewritten at the end.
/// Writes are atomic (formats/atomic_file.h).

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/result.h"

namespace xiray {

/// The default file for a device: the cache folder above plus the device's name; empty when
/// neither XDG_CACHE_HOME nor HOME is set.
std::filesystem::path defaultPipelineCachePath(const VkPhysicalDeviceProperties& properties);

/// Why the driver data `data` cannot be handed to the device `properties` (a header of another
/// device, driver or format), or empty when it fits.
std::string pipelineCacheMismatch(std::span<const uint8_t> data,
                                  const VkPhysicalDeviceProperties& properties);

/// The file contents for driver data `data` (the layout above).
std::vector<uint8_t> encodePipelineCacheFile(std::span<const uint8_t> data);

class PipelineCache {
 public:
  PipelineCache() = default;
  /// Creates the cache for `device`, seeded from `path` when it holds a valid file for this
  /// device (empty path: in memory only). A missing or unusable file is not an error: note()
  /// says what happened, and warning() is true when the file was ignored.
  static Result<PipelineCache> open(VkDevice device, const VkPhysicalDeviceProperties& properties,
                                    std::filesystem::path path);
  ~PipelineCache();
  PipelineCache(PipelineCache&& o) noexcept;
  PipelineCache& operator=(PipelineCache&& o) noexcept;
  PipelineCache(const PipelineCache&) = delete;
  PipelineCache& operator=(const PipelineCache&) = delete;

  /// Writes the driver's current data to the file when it changed since open (creating the
  /// folder); an error names the file. Nothing to do without a path.
  Status save() const;

  VkPipelineCache handle() const { return cache_; }
  const std::filesystem::path& path() const { return path_; }
  /// "loaded 1234 bytes from PATH", "no file yet at PATH", "ignored PATH: …", "in memory only".
  const std::string& note() const { return note_; }
  bool warning() const { return warning_; }

 private:
  void release();
  VkDevice device_ = VK_NULL_HANDLE;
  VkPipelineCache cache_ = VK_NULL_HANDLE;
  std::filesystem::path path_;
  std::vector<uint8_t> loaded_;
  std::string note_;
  bool warning_ = false;
};

}  // namespace xiray
