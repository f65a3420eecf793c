#include "tools/xiray_view/viewer_script.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/faces.h"

namespace xiray {

namespace {

struct VerbSpec {
  const char* name;
  ScriptVerb verb;
  int numbers;  ///< numeric arguments (spin: 2, then an optional word)
  bool text;    ///< one word argument (a name or a path)
  const char* usage;
};

constexpr VerbSpec kVerbs[] = {
    {"orbit", ScriptVerb::Orbit, 2, false, "orbit DAZ DEL"},
    {"pan", ScriptVerb::Pan, 2, false, "pan DX DY"},
    {"zoom", ScriptVerb::Zoom, 1, false, "zoom FACTOR"},
    {"reset", ScriptVerb::Reset, 0, false, "reset"},
    {"mode", ScriptVerb::Mode, 0, true, "mode reference|direct|proxy|resample"},
    {"field", ScriptVerb::Field, 0, true, "field SPEC"},
    {"preset", ScriptVerb::Preset, 0, true, "preset NAME"},
    {"tf", ScriptVerb::TransferFunctionFile, 0, true, "tf FILE"},
    {"lookup", ScriptVerb::Lookup, 0, true, "lookup blend|nearest"},
    {"precision", ScriptVerb::Precision, 0, true, "precision float|double"},
    {"step", ScriptVerb::Step, 1, false, "step DELTA"},
    {"select-point", ScriptVerb::SelectPoint, 1, false, "select-point INDEX"},
    {"screenshot", ScriptVerb::Screenshot, 0, true, "screenshot FILE"},
    {"window-shot", ScriptVerb::WindowShot, 0, true, "window-shot FILE"},
    {"save-camera", ScriptVerb::SaveCamera, 0, true, "save-camera FILE"},
    {"load-camera", ScriptVerb::LoadCamera, 0, true, "load-camera FILE"},
    {"save-tf", ScriptVerb::SaveTransferFunction, 0, true, "save-tf FILE"},
    {"edges", ScriptVerb::Edges, 0, true, "edges on|off"},
    {"surface", ScriptVerb::Surface, 0, true, "surface SPEC|off"},
    {"surface-faces", ScriptVerb::SurfaceFaces, 0, true, "surface-faces SET"},
    {"isolines", ScriptVerb::Isolines, 0, true, "isolines LIST|none"},
    {"spin", ScriptVerb::Spin, 2, false, "spin FRAMES DEGREES [interactive|full]"},
    {"quit", ScriptVerb::Quit, 0, false, "quit"},
};

bool parseNumber(const std::string& word, double& value) {
  try {
    size_t used = 0;
    value = std::stod(word, &used);
    return used == word.size() && std::isfinite(value);
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

std::optional<std::vector<double>> parseIsolines(const std::string& text) {
  std::vector<double> values;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) {
    double v;
    if (!parseNumber(item, v)) return std::nullopt;
    values.push_back(v);
  }
  if (values.empty() || text.back() == ',') return std::nullopt;
  return values;
}

Result<std::vector<ScriptAction>> parseScript(const std::string& text, const std::string& source) {
  std::vector<ScriptAction> actions;
  std::istringstream lines(text);
  std::string line;
  int lineNumber = 0;
  double lastTime = 0.0;
  while (std::getline(lines, line)) {
    ++lineNumber;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    if (w.empty()) continue;
    const std::string where = source + ":" + std::to_string(lineNumber) + ": ";
    ScriptAction a;
    a.line = lineNumber;
    if (!parseNumber(w[0], a.time) || a.time < 0.0)
      return Error{where + "expected a time in seconds >= 0 first, found '" + w[0] + "'"};
    if (a.time < lastTime)
      return Error{where + "expected a time >= " + std::to_string(lastTime) +
                   " (times must not decrease), found " + w[0]};
    lastTime = a.time;
    if (w.size() < 2) return Error{where + "expected an action after the time, found none"};
    const VerbSpec* spec = nullptr;
    for (const VerbSpec& v : kVerbs)
      if (w[1] == v.name) spec = &v;
    if (!spec) {
      std::string names;
      for (const VerbSpec& v : kVerbs) names += (names.empty() ? "" : ", ") + std::string(v.name);
      return Error{where + "unknown action '" + w[1] + "'; expected one of: " + names};
    }
    a.verb = spec->verb;
    const size_t given = w.size() - 2;
    const bool spin = spec->verb == ScriptVerb::Spin;
    const size_t expected = static_cast<size_t>(spec->numbers) + (spec->text ? 1 : 0);
    if (!(given == expected || (spin && given == expected + 1)))
      return Error{where + "expected '" + spec->usage + "', found " + std::to_string(given) +
                   " argument(s)"};
    for (int i = 0; i < spec->numbers; ++i) {
      double v = 0.0;
      if (!parseNumber(w[2 + i], v))
        return Error{where + "'" + spec->usage + "': expected a number, found '" + w[2 + i] + "'"};
      a.numbers.push_back(v);
    }
    if (spec->text) a.text = w[2];
    switch (a.verb) {
      case ScriptVerb::Zoom:
        if (!(a.numbers[0] > 0.0))
          return Error{where + "zoom: expected a factor > 0, found " + w[2]};
        break;
      case ScriptVerb::Step:
        if (a.numbers[0] < 0.0)
          return Error{where + "step: expected a world step >= 0, found " + w[2]};
        break;
      case ScriptVerb::SelectPoint:
        if (a.numbers[0] < 0.0 || a.numbers[0] != std::floor(a.numbers[0]))
          return Error{where + "select-point: expected an index >= 0, found " + w[2]};
        break;
      case ScriptVerb::Lookup:
        if (a.text != "blend" && a.text != "nearest")
          return Error{where + "lookup: expected blend or nearest, found '" + a.text + "'"};
        break;
      case ScriptVerb::Precision:
        if (a.text != "float" && a.text != "double")
          return Error{where + "precision: expected float or double, found '" + a.text + "'"};
        break;
      case ScriptVerb::Edges:
        if (a.text != "on" && a.text != "off")
          return Error{where + "edges: expected on or off, found '" + a.text + "'"};
        break;
      case ScriptVerb::SurfaceFaces:
        if (auto f = parseSurfaceFaces(a.text); !f) return Error{where + "surface-faces: " + f.error()};
        break;
      case ScriptVerb::Isolines:
        if (a.text != "none" && !parseIsolines(a.text))
          return Error{where + "isolines: expected values v1,v2,... or none, found '" + a.text +
                       "'"};
        break;
      case ScriptVerb::Spin:
        if (a.numbers[0] < 1.0 || a.numbers[0] != std::floor(a.numbers[0]) ||
            a.numbers[0] > 100000.0)
          return Error{where + "spin: expected 1..100000 frames, found " + w[2]};
        a.text = given == 3 ? w[4] : "interactive";
        if (a.text != "interactive" && a.text != "full")
          return Error{where + "spin: expected interactive or full, found '" + a.text + "'"};
        break;
      default: break;
    }
    actions.push_back(std::move(a));
  }
  return actions;
}

Result<std::vector<ScriptAction>> readScript(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"script '" + path.string() + "': cannot open the file for reading"};
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Error{"script '" + path.string() + "': read error"};
  return parseScript(text.str(), path.string());
}

}  // namespace xiray
