add_executable(xiray-inspect xiray_inspect.cpp inspect_model.cpp inspect_cache.cpp)
target_link_libraries(xiray-inspect PRIVATE xiray_precompute xiray_formats CLI11::CLI11 nlohmann_json::nlohmann_json)
add_executable(xiray-convert xiray_convert.cpp)
target_link_libraries(xiray-convert PRIVATE xiray_formats CLI11::CLI11)
