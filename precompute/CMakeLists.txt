add_library(xiray_precompute STATIC
  proxy_trace.cpp
  proxy_cluster.cpp
  proxy_precompute.cpp
  proxy_validate.cpp
  resample_grid.cpp
)
target_link_libraries(xiray_precompute PUBLIC xiray_core xiray_formats flann::flann_cpp)
