#pragma once
/// Content hash of a model's canonical geometry (docs/design.md §8 `model_hash`): a proxy cache is
/// valid for exactly the geometry it was computed from, so the runtime recomputes this hash and
/// compares it with the cache's.
///
/// Definition (stable across platforms; documented so other implementations can reproduce it):
/// 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3) over this byte stream,
/// every integer as 32-bit little-endian and every double as its IEEE-754 binary64 bit pattern
/// in little-endian byte order, with −0.0 written as +0.0:
///   "xiray.geometry.v1", element count,
///   per element: coordinate system type (0 cartesian, 1 cylindrical polar, 2 prolate
///   spheroidal), focus (double; 0.0 unless prolate spheroidal), degrees p1 p2 p3, component
///   count, then every Bernstein coefficient in storage order (BernsteinVolume layout).
/// Fields, names and node counts do not enter: a cache serves every field on the geometry.
/// The text form is "fnv1a64:" followed by 16 lower-case hex digits.

#include <cstdint>
#include <string>

#include "core/model.h"

namespace xiray {

/// 64-bit FNV-1a accumulator.
class Fnv1a64 {
 public:
  void bytes(const void* data, size_t size);
  void u32(uint32_t value);
  /// The binary64 bit pattern of `value` (−0.0 folded to +0.0).
  void f64(double value);
  uint64_t value() const { return hash_; }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ull;
};

/// The geometry hash as defined above.
uint64_t modelGeometryHash(const Model& model);
/// "fnv1a64:" + 16 hex digits of modelGeometryHash.
std::string modelGeometryHashString(const Model& model);

/// Content hash of the values a scalar field reference samples (the resample grid's
/// `field_hash`: a grid is valid for exactly the field values it was sampled from, beside the
/// geometry). The same FNV-1a stream conventions over: "xiray.field.v1", the reference's kind
/// and component (core/field.h ScalarFieldRef), and for a stored field its representation,
/// component count and per element either the Bernstein degrees, component count and
/// coefficients, or the grid's n1 n2 n3, value count and values. Derived quantities (ξ, det J)
/// hash their kind alone: the geometry hash covers them.
uint64_t fieldValuesHash(const Model& model, const ScalarFieldRef& field);
std::string fieldValuesHashString(const Model& model, const ScalarFieldRef& field);

}  // namespace xiray
