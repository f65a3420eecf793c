add_library(xiray_runtime STATIC
  vulkan_context.cpp
  gpu_buffers.cpp
  gpu_pipeline.cpp
  pipeline_cache.cpp
  gpu_timestamps.cpp
  gpu_model.cpp
  shader_library.cpp
  depth_peeling.cpp
  peeled_frame.cpp
  segment_list.cpp
  gpu_direct.cpp
  gpu_resample.cpp
  gpu_proxy.cpp
  reference_renderer.cpp
  render_session.cpp
  surface_renderer.cpp
)
target_link_libraries(xiray_runtime PUBLIC xiray_core xiray_formats Vulkan::Vulkan
  nlohmann_json::nlohmann_json ZLIB::ZLIB)

# SPIR-V compiled at build time and embedded (cmake/EmbedSpirv.cmake): file|name[|DEFINE]...
include(${CMAKE_SOURCE_DIR}/cmake/EmbedSpirv.cmake)
xiray_embed_spirv(TARGET xiray_runtime
  SHADERS
    differential.comp|differential_f
    differential.comp|differential_d|XIRAY_DOUBLE
    differential.comp|differential_walk_f|XIRAY_DIFF_WALK
    differential.comp|differential_walk_d|XIRAY_DOUBLE|XIRAY_DIFF_WALK
    peel.vert|peel_vert
    peel.frag|peel_frag
    peel_sort.comp|peel_sort
    peel_select.comp|peel_select
    peel_record.comp|peel_record
    direct.comp|direct
    direct.comp|direct_d|XIRAY_DOUBLE
    direct.comp|direct_list|XIRAY_SEGMENT_LIST
    direct.comp|direct_list_d|XIRAY_DOUBLE|XIRAY_SEGMENT_LIST
    direct.comp|direct_retry|XIRAY_SEGMENT_LIST|XIRAY_DIRECT_RETRY
    direct.comp|direct_retry_d|XIRAY_DOUBLE|XIRAY_SEGMENT_LIST|XIRAY_DIRECT_RETRY
    segment_collect.comp|segment_collect
    resample.comp|resample
    proxy.comp|proxy
    proxy.comp|proxy_list|XIRAY_SEGMENT_LIST
    proxy.comp|proxy_fallback|XIRAY_SEGMENT_LIST|XIRAY_PROXY_FALLBACK
    proxy.comp|proxy_lookup|XIRAY_PROXY_LOOKUP_TEST
)
