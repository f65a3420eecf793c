add_executable(xiray-convert xiray_convert.cpp)
target_link_libraries(xiray-convert PRIVATE xiray_formats CLI11::CLI11)
