#pragma once
/// The creation time that the precompute, the resample grid and the bench write into their
/// files.

#include <string>

namespace xiray {

/// Current UTC time in ISO 8601 ("2026-12-13T01:02:03Z").
std::string isoTimestampUtc();

}  // namespace xiray
