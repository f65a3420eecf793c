add_library(xiray_formats STATIC
  atomic_file.cpp
)
target_link_libraries(xiray_formats PUBLIC xiray_core)
