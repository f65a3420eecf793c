#include "core/model_hash.h"

#include <bit>
#include <cstdio>
#include <cstring>

namespace xiray {

void Fnv1a64::bytes(const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    hash_ ^= p[i];
    hash_ *= 0x100000001b3ull;
  }
}

void Fnv1a64::u32(uint32_t value) {
  unsigned char b[4];
  for (int i = 0; i < 4; ++i) b[i] = static_cast<unsigned char>(value >> (8 * i));
  bytes(b, 4);
}

void Fnv1a64::f64(double value) {
  if (value == 0.0) value = 0.0;  // folds −0.0
  const uint64_t bits = std::bit_cast<uint64_t>(value);
  unsigned char b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(bits >> (8 * i));
  bytes(b, 8);
}

uint64_t modelGeometryHash(const Model& model) {
  Fnv1a64 h;
  static constexpr char kTag[] = "xiray.geometry.v1";
  h.bytes(kTag, sizeof(kTag) - 1);
  h.u32(static_cast<uint32_t>(model.elements.size()));
  for (const Element& e : model.elements) {
    const CoordinateSystem& cs = e.coordinates();
    h.u32(static_cast<uint32_t>(cs.type));
    h.f64(cs.type == CoordinateSystemType::ProlateSpheroidal ? cs.focus : 0.0);
    const BernsteinVolume& g = e.geometry();
    for (int a = 0; a < 3; ++a) h.u32(static_cast<uint32_t>(g.degrees()[a]));
    h.u32(static_cast<uint32_t>(g.components()));
    for (double c : g.coeffs()) h.f64(c);
  }
  return h.value();
}

namespace {
std::string hashText(uint64_t value) {
  char text[32];
  std::snprintf(text, sizeof(text), "fnv1a64:%016llx", static_cast<unsigned long long>(value));
  return text;
}
}  // namespace

std::string modelGeometryHashString(const Model& model) {
  return hashText(modelGeometryHash(model));
}

uint64_t fieldValuesHash(const Model& model, const ScalarFieldRef& field) {
  Fnv1a64 h;
  static constexpr char kTag[] = "xiray.field.v1";
  h.bytes(kTag, sizeof(kTag) - 1);
  h.u32(static_cast<uint32_t>(field.kind));
  h.u32(static_cast<uint32_t>(field.component));
  const bool stored = field.kind == ScalarFieldRef::Kind::FieldComponent ||
                      field.kind == ScalarFieldRef::Kind::FieldMagnitude;
  if (!stored || field.field < 0 || field.field >= static_cast<int>(model.fields.size()))
    return h.value();
  const Field& f = model.fields[field.field];
  h.u32(static_cast<uint32_t>(f.representation));
  h.u32(static_cast<uint32_t>(f.components));
  if (f.representation == FieldRepresentation::Bernstein) {
    h.u32(static_cast<uint32_t>(f.bernstein.size()));
    for (const BernsteinVolume& v : f.bernstein) {
      for (int a = 0; a < 3; ++a) h.u32(static_cast<uint32_t>(v.degrees()[a]));
      h.u32(static_cast<uint32_t>(v.components()));
      for (double c : v.coeffs()) h.f64(c);
    }
  } else {
    h.u32(static_cast<uint32_t>(f.grid.size()));
    for (const GridSamples& g : f.grid) {
      for (int a = 0; a < 3; ++a) h.u32(static_cast<uint32_t>(g.n[a]));
      h.u32(static_cast<uint32_t>(g.values.size()));
      for (double v : g.values) h.f64(v);
    }
  }
  return h.value();
}

std::string fieldValuesHashString(const Model& model, const ScalarFieldRef& field) {
  return hashText(fieldValuesHash(model, field));
}

}  // namespace xiray
