add_library(xiray_formats STATIC
  atomic_file.cpp
  base64.cpp
  vtu_lagrange.cpp
  vtu_data_array.cpp
  vtu_reader.cpp
  vtu_writer.cpp
  image_io.cpp
  json_io.cpp
  ex_basis.cpp
  ex_reader.cpp
  ex_tokenizer.cpp
  ex_headers.cpp
  ex_parser.cpp
  ex_theta.cpp
  ex_assembler.cpp
  ex_writer.cpp
  hdf5_integrity.cpp
  hdf5_probe.cpp
  hdf5_util.cpp
  proxy_cache_reader.cpp
  proxy_cache_writer.cpp
  resample_grid_io.cpp
  resample_grid_build.cpp
  model_io.cpp
)
target_link_libraries(xiray_formats PUBLIC xiray_core)
target_link_libraries(xiray_formats PRIVATE PNG::PNG nlohmann_json::nlohmann_json)
target_link_libraries(xiray_formats PRIVATE tinyxml2::tinyxml2 ZLIB::ZLIB)
target_link_libraries(xiray_formats PRIVATE hdf5::hdf5)
if(XIRAY_MPI)
  # proxy_cache_mpi.h: the parallel cache writer.
  target_sources(xiray_formats PRIVATE proxy_cache_mpi.cpp)
  target_link_libraries(xiray_formats PUBLIC MPI::MPI_C)
endif()
