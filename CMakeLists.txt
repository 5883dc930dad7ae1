cmake_minimum_required(VERSION 3.22)
project(facexfer LANGUAGES CXX VERSION 0.1.0)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every library is position-independent: the video stage's module (host/sfm/CMakeLists.txt)
# links the static core and I/O libraries into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# ...without -fPIC's assumption that any global function may be replaced at load time, which
# keeps GCC from inlining one into its callers (nothing here is meant to be interposed).
add_compile_options(-fno-semantic-interposition)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(FACEXFER_WERROR "Treat warnings as errors (CI)" OFF)
option(FACEXFER_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FACEXFER_BUILD_BENCH "Build the benchmarks" ON)

# Warnings for our own targets only; third-party headers are included as SYSTEM.
# No -Wnull-dereference: GCC 12 reports false positives inside libstdc++ at -O2.
# -Wno-missing-field-initializers: `VkFooCreateInfo ci{VK_STRUCTURE_TYPE_...}` value-initialises
# the other members on purpose; it is the Vulkan idiom, not a mistake.
add_library(facexfer_warnings INTERFACE)
target_compile_options(facexfer_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual -Wno-missing-field-initializers
  $<$<BOOL:${FACEXFER_WERROR}>:-Werror>)

find_package(Vulkan REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_program(SPIRV_DIS spirv-dis)

include(cmake/EmbedShaders.cmake)

# --- compute core: Vulkan + Eigen only -------------------------------------------------------
file(GLOB FACEXFER_SHADERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.comp)
facexfer_embed_shaders(facexfer_shaders ${FACEXFER_SHADERS})

file(GLOB FACEXFER_CORE_SOURCES CONFIGURE_DEPENDS
  host/core/*.cpp host/mesh/*.cpp kernels/*.cpp cpu_reference/*.cpp)
add_library(facexfer_core STATIC ${FACEXFER_CORE_SOURCES})
target_include_directories(facexfer_core PUBLIC ${CMAKE_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(facexfer_core PUBLIC Vulkan::Vulkan Eigen3::Eigen facexfer_shaders Threads::Threads
  PRIVATE facexfer_warnings)
# The CPU reference's loops over fields are written to vectorise (cpu_reference/tv_smooth.cpp):
# -O3 lets GCC do it, -fno-math-errno lets sqrt be the instruction, -fno-trapping-math lets a
# select stand for a branch around a division, -ffp-contract=off keeps a*b+c two roundings in
# its AVX-512 loops (AVX-512 brings FMA; the shader and the plain loops round twice). None
# changes a float result (no -ffast-math: rounding, NaNs, infinities and signed zeros keep IEEE
# semantics).
set_source_files_properties(cpu_reference/tv_smooth.cpp cpu_reference/project.cpp PROPERTIES
  COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math;-ffp-contract=off")

# --- the rest of the host: I/O, stages, SfM, CLI ---------------------------------------------
foreach(dir host/io host/mapping host/transfer host/render host/sfm host/eval host/cli)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(FACEXFER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FACEXFER_BUILD_BENCH AND EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
