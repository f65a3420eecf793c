add_library(xiray_runtime STATIC
  reference_renderer.cpp
)
target_link_libraries(xiray_runtime PUBLIC xiray_core xiray_formats)
