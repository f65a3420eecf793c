#pragma once
/// xiray-inspect on a proxy cache (docs/design.md §8, §10):
///   xiray-inspect CACHE                       header, parameters, storage, per-element table
///   --model MODEL --validate N                N random entry/exit pairs per element traced by
///                                             Newton and compared with the blend and nearest
///                                             lookups (ξ and world errors, fallback rate)
///   --element E --export rays.vtp             element E's proxy chords (VTK PolyData XML) with
///                                             the cached ξ as point data
///   --plot errors.png                         histogram of the validation errors
///   --json                                    every report as one JSON object

#include <filesystem>

namespace xiray {

/// Whether `path` is a proxy cache (HDF5 with format "xiray.proxycache").
bool isProxyCachePath(const std::filesystem::path& path);

/// The cache branch of xiray-inspect: parses its own options (argv[1] is the cache) and
/// returns the exit code: 0 ok, 1 failure (unreadable cache or model, hash mismatch, writing),
/// 2 usage error.
int inspectCacheMain(int argc, char** argv);

}  // namespace xiray
