cmake_minimum_required(VERSION 3.20)
project(parke VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")

option(PARKE_WERROR "Treat warnings as errors" OFF)
option(PARKE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PARKE_FUZZ "Build libFuzzer targets (clang only)" OFF)

add_compile_options(-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes
                    -Wno-unused-parameter -D_DEFAULT_SOURCE)
# messages are truncated to their buffers on purpose (gcc only knows this warning)
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-format-truncation)
endif()
if(PARKE_WERROR)
  add_compile_options(-Werror)
endif()
if(PARKE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PARKE_FUZZ)
  # coverage for libFuzzer in every library, not only in the fuzz targets
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(PARKE_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the shared test clips and photos (tests skip when it is absent)")

find_package(PkgConfig REQUIRED)
pkg_check_modules(AV REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(DAV1D REQUIRED IMPORTED_TARGET dav1d)
pkg_check_modules(XML2 REQUIRED IMPORTED_TARGET libxml-2.0)
pkg_check_modules(V4L2 IMPORTED_TARGET libv4l2)
pkg_check_modules(CMOCKA IMPORTED_TARGET cmocka)
pkg_check_modules(CAIRO IMPORTED_TARGET cairo)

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

add_subdirectory(common)
add_subdirectory(protocol)
add_subdirectory(decoder)
add_subdirectory(encoder)
add_subdirectory(samples)

enable_testing()
add_subdirectory(tests)
