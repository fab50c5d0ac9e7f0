# Folder convention, so that parts can grow without editing build files:
#   FOLDER/*.c            sources of the static library parke_FOLDER
#   FOLDER/parke-*.c      one program each, named after the file, in build/bin/
#   FOLDER/include/       public headers (installed as <parke/...>)
function(parke_folder name)
  cmake_parse_arguments(P "" "" "LIBS" ${ARGN})
  file(GLOB all_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
  file(GLOB prog_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/parke-*.c)
  set(lib_src ${all_src})
  if(prog_src)
    list(REMOVE_ITEM lib_src ${prog_src})
  endif()
  if(NOT lib_src AND NOT PARKE_EXTRA_SRC_${name})
    # a folder with no library code yet still carries its dependencies
    add_library(parke_${name} INTERFACE)
    target_include_directories(parke_${name} INTERFACE
        ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(parke_${name} INTERFACE ${P_LIBS})
  else()
    add_library(parke_${name} STATIC ${lib_src} ${PARKE_EXTRA_SRC_${name}})
    target_include_directories(parke_${name} PUBLIC
        ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(parke_${name} PUBLIC ${P_LIBS})
  endif()
  foreach(src ${prog_src})
    get_filename_component(prog ${src} NAME_WE)
    add_executable(${prog} ${src})
    target_link_libraries(${prog} PRIVATE parke_${name})
  endforeach()
endfunction()

# Turn a text file into a C source defining `const char SYMBOL[]` and
# `const size_t SYMBOL_len`, regenerated whenever the text changes.
function(parke_embed_text out_var input symbol)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${symbol}.c)
  add_custom_command(OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -DIN=${input} -DOUT=${out} -DSYM=${symbol}
              -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
      DEPENDS ${input} ${PROJECT_SOURCE_DIR}/cmake/embed.cmake VERBATIM)
  set(${out_var} ${out} PARENT_SCOPE)
endfunction()
