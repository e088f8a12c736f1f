# Build options shared by every target: warnings, sanitizers, ccache, and the helper that declares a
# module library the same way everywhere (abseil's absl_cc_library, in CMake's own words).
option(KESTREL_BUILD_TESTS "Build the GoogleTest suites under tests/" ON)
option(KESTREL_BUILD_BENCH "Build the Google Benchmark programs under bench/" ON)
option(KESTREL_BUILD_FUZZ "Build libFuzzer targets under fuzz/ (needs clang)" OFF)
option(KESTREL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KESTREL_WERROR "Treat warnings as errors" OFF)

find_program(KESTREL_CCACHE ccache)
if(KESTREL_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${KESTREL_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${KESTREL_CCACHE})
endif()

add_library(kestrel_warnings INTERFACE)
target_compile_options(kestrel_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${KESTREL_WERROR}>:-Werror>)

if(KESTREL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# The fuzz build instruments everything it compiles (libFuzzer's coverage, ASan, UBSan), not only the
# fuzzers' own files: a fuzzer is guided by, and checked in, the library code it calls. (Until
# 2026-12-25 only the fuzzers' files were: the libraries ran uninstrumented - see docs/SECURITY.md.)
# -O1 and line tables only (after the build type's -O2 -g, so they win): the instrumented build takes
# about as long as the uninstrumented one did, and stack traces keep their lines.
if(KESTREL_BUILD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -O1 -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

# kestrel_module(NAME <name> SRCS <files...> DEPS <targets...> [PRIVATE_DEPS <targets...>])
# Declares library kestrel_<name> with aliases kestrel::<name> and Kestrel::<name>; public headers in
# <name>/include/kestrel/<name>/, sources (and internal headers) in <name>/src/. It also installs the
# library and its headers and adds it to the export set, so `find_package(Kestrel)` gives
# Kestrel::<name> and kestrel.pc lists it (cmake/KestrelInstall.cmake): a new module gets both by
# being declared here.
include(GNUInstallDirs)
function(kestrel_module)
  cmake_parse_arguments(M "" "NAME" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(kestrel_${M_NAME} ${M_SRCS})
  add_library(kestrel::${M_NAME} ALIAS kestrel_${M_NAME})
  add_library(Kestrel::${M_NAME} ALIAS kestrel_${M_NAME})
  target_include_directories(kestrel_${M_NAME}
    PUBLIC  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(kestrel_${M_NAME} PUBLIC ${M_DEPS}
    PRIVATE $<BUILD_INTERFACE:kestrel_warnings> ${M_PRIVATE_DEPS})
  set_target_properties(kestrel_${M_NAME} PROPERTIES EXPORT_NAME ${M_NAME})
  install(TARGETS kestrel_${M_NAME} EXPORT KestrelTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
  set_property(GLOBAL APPEND PROPERTY KESTREL_MODULES ${M_NAME})
endfunction()
