cmake_minimum_required(VERSION 3.25)
project(kickgas VERSION 0.4.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(KICKGAS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KICKGAS_NATIVE "Optimise for the build machine (-march=native)" OFF)
option(KICKGAS_BUILD_TESTS "Build the tests" ON)
option(KICKGAS_BUILD_BENCH "Build the benchmarks" ON)

include(cmake/KickgasWarnings.cmake)

find_package(MPI REQUIRED COMPONENTS C)
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "kickgas needs a parallel (MPI-IO) HDF5; on Debian install libhdf5-openmpi-dev")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3 REQUIRED)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)

# Two layers. kickgas_physics: the engine, observers, theory, the replica and the statistics of
# its results; no MPI, no HDF5, no option parsing (their headers are not on its include path,
# so a physics header that includes mpi.h or hdf5.h fails to build: physics_headers below).
# kickgas_core: the driver (the only code that touches MPI), configuration and I/O, on top.
add_library(kickgas_physics
  src/theory.cpp
  src/observable_info.cpp
  src/params.cpp
  src/lattice.cpp
  src/observables.cpp
  src/run.cpp
  src/results.cpp
  src/verdicts.cpp
  src/diagnose_heavy_tails.cpp
  src/diagnose_contact.cpp
  src/diagnose_batches.cpp
  src/pair_scene.cpp
  src/bulk_normals.cpp
  src/drift_kick.cpp
  src/chord_sweep.cpp
  src/pair_scan.cpp
)
target_include_directories(kickgas_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(kickgas_physics SYSTEM PUBLIC ${RANDOM123_INCLUDE_DIR})
target_link_libraries(kickgas_physics PUBLIC Eigen3::Eigen Boost::headers
                      PRIVATE nlohmann_json::nlohmann_json kickgas_warnings)
target_compile_definitions(kickgas_physics PUBLIC KICKGAS_VERSION="${PROJECT_VERSION}")
# No errno from math functions (kickgas never reads it): std::sqrt becomes one instruction
# instead of an instruction, a test and a library call for negative arguments. Same results.
target_compile_options(kickgas_physics PUBLIC -fno-math-errno)
# The vectorised drift-and-kick pass repeats the engine's arithmetic to the bit: no fused
# multiply-adds in its AVX-512 kernel (GCC fuses intrinsics' multiplies and adds by default).
set_source_files_properties(src/drift_kick.cpp src/chord_sweep.cpp src/pair_scan.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

add_library(kickgas_core
  src/config.cpp
  src/options.cpp
  src/driver.cpp
  src/h5io.cpp
  src/result_file.cpp
  src/commands.cpp
  src/checkpoint.cpp
  src/target.cpp
  src/pair_command.cpp
)
target_link_libraries(kickgas_core PUBLIC kickgas_physics Boost::program_options HDF5::HDF5 MPI::MPI_C
                      PRIVATE nlohmann_json::nlohmann_json kickgas_warnings)
target_compile_definitions(kickgas_core PUBLIC OMPI_SKIP_MPICXX=1)

# Every physics header compiles on its own against kickgas_physics alone. The driver's headers
# are the ones listed here; any other header is physics.
set(KICKGAS_DRIVER_HEADERS checkpoint commands config driver h5io options pair_command result_file)
file(GLOB_RECURSE KICKGAS_HEADERS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/include/kickgas
     CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/kickgas/*.hpp)
set(KICKGAS_HEADER_PROBES)
foreach(header IN LISTS KICKGAS_HEADERS)
  string(REGEX REPLACE "\\.hpp$" "" stem ${header})
  if(stem IN_LIST KICKGAS_DRIVER_HEADERS)
    continue()
  endif()
  string(REPLACE "/" "_" probe ${stem})
  set(probe_file ${CMAKE_CURRENT_BINARY_DIR}/physics_headers/${probe}.cpp)
  file(CONFIGURE OUTPUT ${probe_file} CONTENT "#include \"kickgas/${header}\"\n")
  list(APPEND KICKGAS_HEADER_PROBES ${probe_file})
endforeach()
add_library(physics_headers OBJECT ${KICKGAS_HEADER_PROBES})
target_link_libraries(physics_headers PRIVATE kickgas_physics)

add_executable(kickgas src/main.cpp)
target_link_libraries(kickgas PRIVATE kickgas_core kickgas_warnings)
install(TARGETS kickgas RUNTIME DESTINATION bin)

if(KICKGAS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KICKGAS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
