#pragma once
/// What xiray-bench is asked to do and how it is planned (tools/xiray_bench.cpp is the command
/// line): the request as parsed, its columns (a mode, and for resample a grid size), and the
/// checked lists and settings that the run follows, refused with a usage error and message.
/// Neighbours: tools/bench_run.h (the run and what it measured), tools/bench_reports.h (the
/// report files), tools/bench_schedule.h (the order of the frames).

#include <optional>
#include <string>
#include <vector>

#include "precompute/proxy_precompute.h"
#include "runtime/render_session.h"

namespace xiray::bench {

/// The command line.
struct BenchRequest {
  std::string model;
  std::string field;
  std::string tf = "cool-warm";
  std::string orbit = "30,20,0";
  std::string up = "0,0,1";
  double fovDegrees = 30.0;
  double step = 0.0;
  std::string integration = "preintegrated";
  bool converged = false;
  std::string cache;
  std::string gridDir;
  std::string sizes = "128,256,512,1024";
  std::string modes = "reference,direct,proxy,resample";
  std::string resampleN = "256,500";
  int repeat = 3;
  int warmup = 1;
  double threshold = 1.0 / 255.0;
  double heatmapScale = 0.25;
  int panelSize = 0;
  int facePoints = 5;
  std::string clusters = "auto";
  std::string proxyLookup = "blend";
  int threads = 0;
  std::string device;
  std::string title;
  bool compareSeed = false;
  bool interleave = false;
  bool quiet = false;
  std::string out;
};

/// One column of the tables: a mode, and for resample the grid size.
struct Column {
  RenderMode mode = RenderMode::Reference;
  int resampleN = 0;

  /// "reference", "direct", "proxy", "resample256".
  std::string slug() const {
    return mode == RenderMode::Resample ? "resample" + std::to_string(resampleN) : toString(mode);
  }
  /// "reference", "resample 256".
  std::string name() const {
    return mode == RenderMode::Resample ? "resample " + std::to_string(resampleN) : toString(mode);
  }
  /// The seed's column names: "Reference (CPU)", "Resampling 256³".
  std::string heading() const {
    switch (mode) {
      case RenderMode::Reference: return "Reference (CPU)";
      case RenderMode::Direct: return "Direct (GPU)";
      case RenderMode::Proxy: return "Proxy-ray";
      case RenderMode::Resample: return "Resampling " + std::to_string(resampleN) + "³";
    }
    return "";
  }
};

/// A refusal: the exit code and the message (printed after "xiray-bench: ").
struct Failure {
  int code;
  std::string message;
};

/// The parsed and checked lists of the command line.
struct BenchPlan {
  std::vector<int> sizes;
  std::vector<Column> columns;  ///< reference first (it is what the others are compared with)
  ProxyLookupMode lookup = ProxyLookupMode::Blend;
  IntegrationMethod integration = IntegrationMethod::Preintegrated;
  ProxyPrecomputeOptions precompute;
  int panelSize = 0;
};

/// Splits "a,b,c" into items; empty items are an error.
bool splitList(const std::string& text, std::vector<std::string>& out);

/// Parses a whole decimal integer within ±1e9.
bool parseInt(const std::string& text, int& value);

/// Parses and checks the request's lists and settings into `p`; the refusal when one is wrong.
std::optional<Failure> plan(const BenchRequest& r, BenchPlan& p);

}  // namespace xiray::bench
