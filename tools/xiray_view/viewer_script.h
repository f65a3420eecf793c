#pragma once
/// Scripts of timed actions for xiray-view --script FILE (automated runs, tests, benchmarks).
///
/// One action per line: `TIME ACTION [ARGUMENTS]`, TIME in seconds after the window opened;
/// `#` starts a comment, blank lines are skipped. An action runs once its time has come and
/// every earlier action is done (a screenshot waits for the refined full-size frame, a
/// reference frame included). Times must not decrease.
///
///   orbit DAZ DEL          turn the camera by DAZ, DEL degrees (azimuth, elevation)
///   pan DX DY              move the view by DX, DY pixels of the render (x right, y down)
///   zoom FACTOR            scale the eye distance by FACTOR > 0 (< 1 = closer)
///   reset                  back to the initial view
///   mode NAME              reference | direct | proxy | resample
///   field SPEC             as xiray-render --field (NAME, NAME[i], NAME:magnitude, xi1, detJ…)
///   preset NAME            transfer-function preset (three-band, three-band-context, cool-warm, viridis)
///   tf FILE                transfer function from a JSON file (ours or ParaView's)
///   lookup blend|nearest   proxy lookup
///   precision float|double GPU precision (direct)
///   step DELTA             world sampling step (0 = default)
///   select-point INDEX     select a transfer-function control point in the editor
///   screenshot FILE        the rendered image (render size, opaque PNG, as xiray-render)
///   window-shot FILE       the whole window with the panel (PNG)
///   save-camera FILE       the camera (xiray.camera JSON, as xiray-render --camera reads)
///   load-camera FILE       show the camera of a JSON file
///   save-tf FILE           the transfer function (xiray.transfer-function JSON)
///   edges on|off           draw the element boundaries over the volume (core/edges.h)
///   surface SPEC|off       the surface colour map of field SPEC over the volume (as
///                          xiray-render --surface; computed for still frames)
///   surface-faces SET      its faces: exterior, xiN=0 or xiN=1
///   isolines LIST|none     its isolines at v1,v2,... (none: no isolines)
///   spin FRAMES DEGREES [interactive|full]
///                          FRAMES frames, each turning DEGREES in azimuth, rendered at the
///                          interaction resolution (default) or full size, then one line of
///                          frame statistics on stdout
///   quit                   exit with status 0 (at once: it does not wait for a refined frame)

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/result.h"

namespace xiray {

enum class ScriptVerb {
  Orbit,
  Pan,
  Zoom,
  Reset,
  Mode,
  Field,
  Preset,
  TransferFunctionFile,
  Lookup,
  Precision,
  Step,
  SelectPoint,
  Screenshot,
  WindowShot,
  SaveCamera,
  LoadCamera,
  SaveTransferFunction,
  Edges,
  Surface,
  SurfaceFaces,
  Isolines,
  Spin,
  Quit
};

struct ScriptAction {
  double time = 0.0;  ///< seconds after the window opened
  ScriptVerb verb = ScriptVerb::Quit;
  std::vector<double> numbers;  ///< orbit, pan, zoom, step, select-point, spin (frames, degrees)
  std::string text;             ///< names and file paths; spin: "interactive" or "full"
  int line = 0;                 ///< 1-based line in the script, for messages
};

/// Parses a script; `source` names it in messages ("script.txt:3: …").
Result<std::vector<ScriptAction>> parseScript(const std::string& text, const std::string& source);
/// Isoline values "v1,v2,..." (at least one, finite); nullopt where the text is not such a list.
std::optional<std::vector<double>> parseIsolines(const std::string& text);
/// Reads and parses a script file.
Result<std::vector<ScriptAction>> readScript(const std::filesystem::path& path);

}  // namespace xiray
