#include "formats/json_io.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "formats/atomic_file.h"

namespace xiray {

namespace {

using nlohmann::json;

constexpr const char* kCameraFormat = "xiray.camera";
constexpr const char* kTransferFunctionFormat = "xiray.transfer-function";
constexpr int kVersion = 1;

/// Parses text; the error gives the line and column of a syntax error.
Result<json> parse(const std::string& text, const std::string& source) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    const size_t byte = std::min<size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    const size_t line = 1 + std::count(text.begin(), text.begin() + byte, '\n');
    const size_t lineStart = text.rfind('\n', byte == 0 ? 0 : byte - 1);
    const size_t column = byte - (lineStart == std::string::npos ? 0 : lineStart + 1) + 1;
    return Error{source + ":" + std::to_string(line) + ":" + std::to_string(column) +
                 ": expected valid JSON: " + e.what()};
  }
}

std::string typeName(const json& j) { return j.type_name(); }

/// Checks "format" and "version".
Status checkHeader(const json& j, const std::string& source, const std::string& format) {
  if (!j.is_object())
    return Error{source + ": expected a JSON object, found " + typeName(j)};
  if (!j.contains("format") || !j["format"].is_string())
    return Error{source + ": expected \"format\": \"" + format + "\", found none"};
  const std::string found = j["format"].get<std::string>();
  if (found != format)
    return Error{source + ": expected \"format\": \"" + format + "\", found \"" + found + "\""};
  if (!j.contains("version") || !j["version"].is_number_integer())
    return Error{source + ": expected an integer \"version\" (" + std::to_string(kVersion) +
                 "), found none"};
  const int version = j["version"].get<int>();
  if (version != kVersion)
    return Error{source + ": expected version " + std::to_string(kVersion) + ", found " +
                 std::to_string(version)};
  return Ok{};
}

Result<Eigen::Vector3d> vector3(const json& j, const char* key, const std::string& source) {
  if (!j.contains(key)) return Error{source + ": expected \"" + key + "\": [x, y, z], found none"};
  const json& v = j[key];
  if (!v.is_array() || v.size() != 3 || !std::all_of(v.begin(), v.end(), [](const json& e) {
        return e.is_number();
      }))
    return Error{source + ": expected \"" + key + "\" to be 3 numbers, found " + v.dump()};
  return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

Result<double> number(const json& j, const char* key, double fallback, const std::string& source) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_number())
    return Error{source + ": expected \"" + key + "\" to be a number, found " + j[key].dump()};
  return j[key].get<double>();
}

json array3(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }

/// Piecewise-linear value of flat (x, v) pairs at x; pairs sorted by x.
double piecewise(const std::vector<std::pair<double, double>>& pts, double x) {
  if (x <= pts.front().first) return pts.front().second;
  if (x >= pts.back().first) return pts.back().second;
  for (size_t i = 1; i < pts.size(); ++i) {
    if (x < pts[i].first) {
      const auto& [x0, v0] = pts[i - 1];
      const auto& [x1, v1] = pts[i];
      return x1 > x0 ? v0 + (x - x0) / (x1 - x0) * (v1 - v0) : v1;
    }
  }
  return pts.back().second;
}

Result<TransferFunction> paraViewPreset(const json& p, const std::string& where) {
  TransferFunction tf;
  tf.rescale = true;
  if (!p.is_object()) return Error{where + ": expected an object, found " + typeName(p)};
  if (p.contains("Name") && p["Name"].is_string()) tf.name = p["Name"].get<std::string>();
  if (!p.contains("RGBPoints") || !p["RGBPoints"].is_array())
    return Error{where + " ('" + tf.name + "'): expected \"RGBPoints\" [x, r, g, b, …], found none"};
  const json& rgb = p["RGBPoints"];
  if (rgb.empty() || rgb.size() % 4 != 0 ||
      !std::all_of(rgb.begin(), rgb.end(), [](const json& e) { return e.is_number(); }))
    return Error{where + " ('" + tf.name +
                 "'): expected \"RGBPoints\" to be a multiple of 4 numbers, found " +
                 std::to_string(rgb.size()) + " entries"};
  struct ColourPoint { double x, r, g, b; };
  std::vector<ColourPoint> colours;
  for (size_t i = 0; i < rgb.size(); i += 4)
    colours.push_back({rgb[i].get<double>(), rgb[i + 1].get<double>(), rgb[i + 2].get<double>(),
                       rgb[i + 3].get<double>()});
  std::vector<std::pair<double, double>> opacity;
  if (p.contains("Points")) {
    const json& op = p["Points"];
    if (!op.is_array() || op.empty() || op.size() % 4 != 0 ||
        !std::all_of(op.begin(), op.end(), [](const json& e) { return e.is_number(); }))
      return Error{where + " ('" + tf.name +
                   "'): expected \"Points\" to be a multiple of 4 numbers [x, a, midpoint, "
                   "sharpness, …], found " + op.dump().substr(0, 80)};
    for (size_t i = 0; i < op.size(); i += 4)
      opacity.emplace_back(op[i].get<double>(), op[i + 1].get<double>());
  } else {
    opacity = {{colours.front().x, 0.0}, {colours.back().x, 1.0}};
  }
  for (size_t i = 1; i < colours.size(); ++i)
    if (colours[i].x < colours[i - 1].x)
      return Error{where + " ('" + tf.name + "'): expected \"RGBPoints\" x sorted, found " +
                   std::to_string(colours[i].x) + " after " + std::to_string(colours[i - 1].x)};
  for (size_t i = 1; i < opacity.size(); ++i)
    if (opacity[i].first < opacity[i - 1].first)
      return Error{where + " ('" + tf.name + "'): expected \"Points\" x sorted, found " +
                   std::to_string(opacity[i].first) + " after " +
                   std::to_string(opacity[i - 1].first)};
  // Merge: every colour point and every opacity point becomes a control point.
  std::vector<double> xs;
  for (const auto& c : colours) xs.push_back(c.x);
  for (const auto& o : opacity) xs.push_back(o.first);
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::vector<std::pair<double, double>> r, g, b;
  for (const auto& c : colours) {
    r.emplace_back(c.x, c.r);
    g.emplace_back(c.x, c.g);
    b.emplace_back(c.x, c.b);
  }
  for (double x : xs)
    tf.points.push_back({x, std::clamp(piecewise(r, x), 0.0, 1.0),
                         std::clamp(piecewise(g, x), 0.0, 1.0),
                         std::clamp(piecewise(b, x), 0.0, 1.0),
                         std::clamp(piecewise(opacity, x), 0.0, 1.0)});
  if (auto v = tf.validate(); !v) return Error{where + ": " + v.error()};
  return tf;
}

}  // namespace

std::string cameraToJson(const Camera& c) {
  json j;
  j["format"] = kCameraFormat;
  j["version"] = kVersion;
  j["projection"] = c.orthographic ? "orthographic" : "perspective";
  j["eye"] = array3(c.eye);
  j["centre"] = array3(c.centre);
  j["up"] = array3(c.up);
  j["fovYDegrees"] = c.fovYDegrees;
  j["viewHeight"] = c.viewHeight;
  return j.dump(2) + "\n";
}

Result<Camera> cameraFromJson(const std::string& text, const std::string& source) {
  auto parsed = parse(text, source);
  if (!parsed) return Error{parsed.error()};
  const json& j = *parsed;
  if (auto h = checkHeader(j, source, kCameraFormat); !h) return Error{h.error()};
  Camera c;
  const std::string projection = j.value("projection", std::string("perspective"));
  if (projection != "perspective" && projection != "orthographic")
    return Error{source + ": expected \"projection\" \"perspective\" or \"orthographic\", found \"" +
                 projection + "\""};
  c.orthographic = projection == "orthographic";
  auto eye = vector3(j, "eye", source);
  if (!eye) return Error{eye.error()};
  auto centre = vector3(j, "centre", source);
  if (!centre) return Error{centre.error()};
  auto up = vector3(j, "up", source);
  if (!up) return Error{up.error()};
  auto fov = number(j, "fovYDegrees", c.fovYDegrees, source);
  if (!fov) return Error{fov.error()};
  auto height = number(j, "viewHeight", c.viewHeight, source);
  if (!height) return Error{height.error()};
  c.eye = *eye;
  c.centre = *centre;
  c.up = *up;
  c.fovYDegrees = *fov;
  c.viewHeight = *height;
  if (!c.valid())
    return Error{source + ": expected eye != centre, up not parallel to the view direction, "
                          "0 < fovYDegrees < 180 and viewHeight > 0; found " + j.dump()};
  return c;
}

Status writeCamera(const std::filesystem::path& path, const Camera& camera) {
  return writeFileAtomically(path, cameraToJson(camera));
}

Result<Camera> readCamera(const std::filesystem::path& path) {
  auto text = readFile(path);
  if (!text) return Error{text.error()};
  return cameraFromJson(*text, path.string());
}

std::string transferFunctionToJson(const TransferFunction& tf) {
  json j;
  j["format"] = kTransferFunctionFormat;
  j["version"] = kVersion;
  j["name"] = tf.name;
  j["rescale"] = tf.rescale;
  j["referenceStep"] = tf.referenceStep;
  json points = json::array();
  for (const auto& p : tf.points) points.push_back(json::array({p.x, p.r, p.g, p.b, p.a}));
  j["points"] = points;
  return j.dump(2) + "\n";
}

Result<TransferFunction> transferFunctionFromJson(const std::string& text,
                                                  const std::string& source) {
  auto parsed = parse(text, source);
  if (!parsed) return Error{parsed.error()};
  const json& j = *parsed;
  if (auto h = checkHeader(j, source, kTransferFunctionFormat); !h) return Error{h.error()};
  TransferFunction tf;
  if (j.contains("name")) {
    if (!j["name"].is_string())
      return Error{source + ": expected \"name\" to be a string, found " + j["name"].dump()};
    tf.name = j["name"].get<std::string>();
  }
  if (j.contains("rescale")) {
    if (!j["rescale"].is_boolean())
      return Error{source + ": expected \"rescale\" true or false, found " + j["rescale"].dump()};
    tf.rescale = j["rescale"].get<bool>();
  }
  auto step = number(j, "referenceStep", 0.0, source);
  if (!step) return Error{step.error()};
  tf.referenceStep = *step;
  if (!j.contains("points") || !j["points"].is_array())
    return Error{source + ": expected \"points\": [[x, r, g, b, a], …], found none"};
  const json& pts = j["points"];
  for (size_t i = 0; i < pts.size(); ++i) {
    const json& p = pts[i];
    if (!p.is_array() || p.size() != 5 ||
        !std::all_of(p.begin(), p.end(), [](const json& e) { return e.is_number(); }))
      return Error{source + ": point " + std::to_string(i) +
                   ": expected [x, r, g, b, a] (5 numbers), found " + p.dump()};
    tf.points.push_back({p[0].get<double>(), p[1].get<double>(), p[2].get<double>(),
                         p[3].get<double>(), p[4].get<double>()});
  }
  if (auto v = tf.validate(); !v) return Error{source + ": " + v.error()};
  return tf;
}

Status writeTransferFunction(const std::filesystem::path& path, const TransferFunction& tf) {
  if (auto v = tf.validate(); !v) return Error{"cannot write '" + path.string() + "': " + v.error()};
  return writeFileAtomically(path, transferFunctionToJson(tf));
}

Result<std::vector<TransferFunction>> paraViewPresetsFromJson(const std::string& text,
                                                              const std::string& source) {
  auto parsed = parse(text, source);
  if (!parsed) return Error{parsed.error()};
  const json& j = *parsed;
  std::vector<TransferFunction> out;
  if (j.is_object()) {
    auto tf = paraViewPreset(j, source);
    if (!tf) return Error{tf.error()};
    out.push_back(std::move(*tf));
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) {
      auto tf = paraViewPreset(j[i], source + ": preset " + std::to_string(i));
      if (!tf) return Error{tf.error()};
      out.push_back(std::move(*tf));
    }
  } else {
    return Error{source + ": expected a list of ParaView presets, found " + typeName(j)};
  }
  if (out.empty()) return Error{source + ": expected at least one ParaView preset, found none"};
  return out;
}

Result<TransferFunction> readTransferFunction(const std::filesystem::path& path,
                                              const std::string& presetName) {
  auto text = readFile(path);
  if (!text) return Error{text.error()};
  const std::string source = path.string();
  auto parsed = parse(*text, source);
  if (!parsed) return Error{parsed.error()};
  if (parsed->is_object() && parsed->contains("format")) {
    auto tf = transferFunctionFromJson(*text, source);
    if (tf && !presetName.empty() && tf->name != presetName)
      return Error{source + ": expected the transfer function '" + presetName + "', found '" +
                   tf->name + "'"};
    return tf;
  }
  auto presets = paraViewPresetsFromJson(*text, source);
  if (!presets) return Error{presets.error()};
  if (presetName.empty()) return std::move(presets->front());
  std::string names;
  for (auto& p : *presets) {
    if (p.name == presetName) return std::move(p);
    names += (names.empty() ? "'" : ", '") + p.name + "'";
  }
  return Error{source + ": expected a ParaView preset named '" + presetName + "', found " + names};
}

}  // namespace xiray
