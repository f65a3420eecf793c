add_library(xiray_core STATIC
  bernstein.cpp
  coordinate_system.cpp
  element.cpp
  basis_conversion.cpp
  field.cpp
  model.cpp
  newton.cpp
  progress.cpp
  builtin.cpp
  camera.cpp
  image.cpp
  transfer_function.cpp
  integral.cpp
  preintegration.cpp
  model_hash.cpp
  proxy.cpp
  bvh.cpp
  faces.cpp
  locate.cpp
  segments.cpp
  model_summary.cpp
  refine.cpp
  timestamp.cpp
  edges.cpp
)
target_link_libraries(xiray_core PUBLIC Eigen3::Eigen Threads::Threads)
