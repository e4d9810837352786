# Google Benchmark programs: bench/<name>_bench.cc -> preflight_<name>_bench.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(preflight_${name} ${src})
  target_link_libraries(preflight_${name} PRIVATE preflight_cli_lib benchmark::benchmark preflight_warnings)
endforeach()
