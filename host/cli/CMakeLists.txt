file(GLOB FACEXFER_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The sample video's path and the video stage's option check need no OpenCV; the rest of the
# stage is loaded as a module (host/sfm/module.h): the binary does not link OpenCV or dlib.
add_executable(facexfer ${FACEXFER_CLI_SOURCES} ${CMAKE_SOURCE_DIR}/host/sfm/sample_video.cpp
  ${CMAKE_SOURCE_DIR}/host/sfm/reconstruct_options.cpp)
# Every stage library that exists is linked; each cmd_*.cpp uses the ones it needs.
target_link_libraries(facexfer PRIVATE facexfer_core facexfer_warnings ${CMAKE_DL_LIBS})
if(TARGET facexfer_sfm_module)
  add_dependencies(facexfer facexfer_sfm_module)
endif()
foreach(lib facexfer_io facexfer_mapping facexfer_transfer facexfer_render facexfer_eval)
  if(TARGET ${lib})
    target_link_libraries(facexfer PRIVATE ${lib})
  endif()
endforeach()
set_target_properties(facexfer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# Where the set-up keeps the sample data and video (.cache/), for the defaults of demo.
target_compile_definitions(facexfer PRIVATE FACEXFER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
