find_package(GTest REQUIRED)
include(GoogleTest)

# Tests read the real meshes from ../shared/data (never copied into the repository); the
# FACEXFER_DATA environment variable overrides the folder at run time.
set(FACEXFER_TEST_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared face meshes")

add_library(facexfer_testing STATIC common/test_data.cpp common/vk_fixture.cpp)
target_include_directories(facexfer_testing PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(facexfer_testing PUBLIC
  FACEXFER_TEST_DATA_DIR="${FACEXFER_TEST_DATA_DIR}"
  FACEXFER_BINARY_DIR="${CMAKE_BINARY_DIR}"
  FACEXFER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(facexfer_testing PUBLIC facexfer_core GTest::gtest PRIVATE facexfer_warnings)

# facexfer_add_test(NAME SOURCES... [LIBS ...]) : one GoogleTest executable, its cases in CTest.
function(facexfer_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE facexfer_testing GTest::gtest_main facexfer_warnings ${T_LIBS})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${T_TIMEOUT}
    ENVIRONMENT "FACEXFER_VALIDATION=1")
endfunction()

foreach(dir core kernels io cli clients mapping transfer render sfm eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
