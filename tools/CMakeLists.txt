add_executable(xiray-inspect xiray_inspect.cpp inspect_model.cpp inspect_cache.cpp)
target_link_libraries(xiray-inspect PRIVATE xiray_formats CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(xiray-inspect PRIVATE xiray_precompute)
add_executable(xiray-precompute xiray_precompute.cpp)
target_link_libraries(xiray-precompute PRIVATE xiray_precompute xiray_formats CLI11::CLI11)
target_compile_definitions(xiray-precompute PRIVATE XIRAY_VERSION="${PROJECT_VERSION}")
add_executable(xiray-render xiray_render.cpp)
target_link_libraries(xiray-render PRIVATE xiray_runtime xiray_formats CLI11::CLI11 nlohmann_json::nlohmann_json)
add_executable(xiray-convert xiray_convert.cpp)
target_link_libraries(xiray-convert PRIVATE xiray_formats CLI11::CLI11)
add_executable(xiray-bench xiray_bench.cpp bench_plan.cpp bench_run.cpp bench_reports.cpp
  bench_plot.cpp)
target_link_libraries(xiray-bench PRIVATE xiray_runtime xiray_precompute xiray_formats CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(xiray-bench PRIVATE XIRAY_VERSION="${PROJECT_VERSION}")
# xiray-view (tools/xiray_view/): GLFW + Vulkan + Dear ImGui from Debian's libimgui-dev (core
# from libimgui; its GLFW and Vulkan backends compiled from the sources the package ships).
find_package(glfw3 3.3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
set(XIRAY_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends)
add_library(xiray_imgui_backends STATIC
  ${XIRAY_IMGUI_BACKENDS}/imgui_impl_glfw.cpp ${XIRAY_IMGUI_BACKENDS}/imgui_impl_vulkan.cpp)
target_include_directories(xiray_imgui_backends PUBLIC /usr/include/imgui/backends)
target_compile_options(xiray_imgui_backends PRIVATE -w)  # third-party sources
target_link_libraries(xiray_imgui_backends PUBLIC PkgConfig::IMGUI glfw Vulkan::Vulkan)
add_library(xiray_view_core STATIC xiray_view/viewer_orbit.cpp xiray_view/viewer_script.cpp)
target_link_libraries(xiray_view_core PUBLIC xiray_core)
add_executable(xiray-view xiray_view/xiray_view.cpp xiray_view/viewer_app.cpp
  xiray_view/viewer_panel.cpp xiray_view/viewer_actions.cpp xiray_view/viewer_window.cpp
  xiray_view/viewer_tf_editor.cpp xiray_view/viewer_reference.cpp xiray_view/viewer_surface.cpp)
target_link_libraries(xiray-view PRIVATE xiray_view_core xiray_imgui_backends xiray_runtime
  xiray_formats CLI11::CLI11)
