file(GLOB FACEXFER_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(facexfer ${FACEXFER_CLI_SOURCES})
# Every stage library that exists is linked; each cmd_*.cpp uses the ones it needs.
target_link_libraries(facexfer PRIVATE facexfer_core facexfer_warnings)
foreach(lib facexfer_io facexfer_mapping facexfer_transfer facexfer_render facexfer_sfm facexfer_eval)
  if(TARGET ${lib})
    target_link_libraries(facexfer PRIVATE ${lib})
  endif()
endforeach()
set_target_properties(facexfer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# Where the set-up keeps the sample data and video (.cache/), for the defaults of demo.
target_compile_definitions(facexfer PRIVATE FACEXFER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
