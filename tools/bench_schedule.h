// xiray-bench's frame schedule: the order in which the (column, size) cells render their
// warm-up and timed frames. A pure function, so that the order can be tested without a device.
//
// Back to back (the default): column by column, size by size, each cell's warm-up frames then
// its timed frames (A A A A, B B B B, …).
//
// Interleaved (--interleave): size by size; at each size the reference column (when
// `referenceFirst`) renders one frame (it is the error baseline, not a timing to compare), then
// the warm-up frames of every other column (round-robin), then the timed frames round-robin over
// those columns (A B C A B C …), so that a change in the machine's load hits every mode alike.
#pragma once

#include <cstddef>
#include <vector>

namespace xiray {

struct BenchFrame {
  size_t column = 0;  ///< index into the plan's columns
  int size = 0;       ///< image size (pixels per side)
  bool timed = false; ///< false: a warm-up frame, not measured

  bool operator==(const BenchFrame& o) const {
    return column == o.column && size == o.size && timed == o.timed;
  }
};

/// The frames of a run in the order they render. `columns` columns (column 0 is the reference
/// when `referenceFirst`), `sizes` in the order given, `warmup` untimed and `repeat` timed frames
/// per cell. With `interleave` and `referenceFirst`, the reference renders one timed frame per
/// size and no warm-up.
inline std::vector<BenchFrame> benchSchedule(size_t columns, const std::vector<int>& sizes,
                                             int warmup, int repeat, bool interleave,
                                             bool referenceFirst) {
  std::vector<BenchFrame> out;
  if (warmup < 0) warmup = 0;
  if (repeat < 0) repeat = 0;
  if (!interleave) {
    for (size_t c = 0; c < columns; ++c)
      for (int s : sizes) {
        for (int f = 0; f < warmup; ++f) out.push_back({c, s, false});
        for (int f = 0; f < repeat; ++f) out.push_back({c, s, true});
      }
    return out;
  }
  const size_t first = referenceFirst && columns > 0 ? 1 : 0;
  for (int s : sizes) {
    if (first) out.push_back({0, s, true});
    for (int f = 0; f < warmup; ++f)
      for (size_t c = first; c < columns; ++c) out.push_back({c, s, false});
    for (int f = 0; f < repeat; ++f)
      for (size_t c = first; c < columns; ++c) out.push_back({c, s, true});
  }
  return out;
}

}  // namespace xiray
