#include "core/integral.h"

#include <sstream>

namespace xiray {

const char* integrationMethodName(IntegrationMethod method) {
  return method == IntegrationMethod::Sampled ? "sampled" : "preintegrated";
}

Result<IntegrationMethod> parseIntegrationMethod(const std::string& name) {
  for (IntegrationMethod m : {IntegrationMethod::Preintegrated, IntegrationMethod::Sampled})
    if (name == integrationMethodName(m)) return m;
  return Error{"unknown integration method '" + name +
               "'; expected one of: preintegrated, sampled"};
}

Result<ResolvedSteps> resolveSteps(const Box3& bounds, const IntegralOptions& options,
                                   const TransferFunction& transferFunction) {
  if (bounds.empty() || !(bounds.diagonal() > 0.0))
    return Error{"rendering integral: expected a model with a non-empty bounding box"};
  auto bad = [](double v) { return !(v >= 0.0) || !std::isfinite(v); };
  if (bad(options.step) || bad(options.referenceStep) || bad(transferFunction.referenceStep)) {
    std::ostringstream m;
    m << "rendering integral: expected steps >= 0, found step " << options.step
      << ", reference step " << options.referenceStep << ", transfer function reference step "
      << transferFunction.referenceStep;
    return Error{m.str()};
  }
  ResolvedSteps r;
  const double fallback = defaultStep(bounds);
  r.step = options.step > 0.0 ? options.step : fallback;
  r.referenceStep = transferFunction.referenceStep > 0.0 ? transferFunction.referenceStep
                    : options.referenceStep > 0.0       ? options.referenceStep
                                                        : fallback;
  if (r.step < 1e-6 * bounds.diagonal()) {
    std::ostringstream m;
    m << "rendering integral: step " << r.step << " is below 1e-6 of the bounding-box diagonal "
      << bounds.diagonal() << "; expected a larger step";
    return Error{m.str()};
  }
  r.stepRatio = r.step / r.referenceStep;
  r.method = options.method;
  return r;
}

}  // namespace xiray
