# Sample programs on the public API (parke-call, parke-rd) land here.
file(GLOB sample_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/parke-*.c)
foreach(src ${sample_src})
  get_filename_component(prog ${src} NAME_WE)
  add_executable(${prog} ${src})
  target_link_libraries(${prog} PRIVATE parke_encoder)
endforeach()
