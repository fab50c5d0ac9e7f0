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
pkg_check_modules(XML2 REQUIRED IMPORTED_TARGET libxml-2.0)
pkg_check_modules(V4L2 IMPORTED_TARGET libv4l2)
pkg_check_modules(CMOCKA IMPORTED_TARGET cmocka)
pkg_check_modules(CAIRO IMPORTED_TARGET cairo)

include(cmake/parke.cmake)

add_subdirectory(common)
add_subdirectory(protocol)
add_subdirectory(decoder)
add_subdirectory(encoder)
add_subdirectory(samples)

enable_testing()
add_subdirectory(tests)
