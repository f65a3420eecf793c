add_library(xiray_precompute STATIC
  proxy_baseline_fit.cpp
  proxy_trace.cpp
  proxy_cluster.cpp
  proxy_precompute.cpp
  proxy_validate.cpp
  resample_grid.cpp
)
target_link_libraries(xiray_precompute PUBLIC xiray_core xiray_formats flann::flann_cpp)
if(XIRAY_MPI)
  target_sources(xiray_precompute PRIVATE mpi_precompute.cpp)
  target_link_libraries(xiray_precompute PUBLIC MPI::MPI_C)
endif()
