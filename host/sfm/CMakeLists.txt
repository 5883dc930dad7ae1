# facexfer_sfm: the video-to-3D stage (CPU) and the dlib face detector it shares with
# `facexfer landmarks`. dlib's imported target puts its headers on the SYSTEM include path, so
# they stay outside our -Werror warnings. OpenCV (decoding, optical flow, Delaunay) and dlib are
# used here and nowhere else in the project.
find_package(dlib REQUIRED)
# Debian 12's libopencv-dev 4.6: video holds cv::DISOpticalFlow; imgcodecs writes the debug PNGs.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio video)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

file(GLOB FACEXFER_SFM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER FACEXFER_SFM_SOURCES EXCLUDE REGEX "/module_entry\\.cpp$")
add_library(facexfer_sfm STATIC ${FACEXFER_SFM_SOURCES})
# OpenCV's imported targets carry no include folder in Debian's config; add it as SYSTEM so its
# headers (which trip -Wdeprecated-enum-enum-conversion in C++20) stay outside -Werror.
target_include_directories(facexfer_sfm SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(facexfer_sfm PRIVATE FACEXFER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(facexfer_sfm
  PUBLIC facexfer_core facexfer_io
  PRIVATE dlib::dlib ${OpenCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads facexfer_warnings)

# libfacexfer_sfm.so: the stage as a module that the CLI loads only for reconstruct, demo and
# landmarks (host/sfm/module.h says why). Beside the binary, where host/cli/sfm_module.cpp looks.
# --exclude-libs,ALL keeps the symbols of the static libraries linked in (core, I/O, the stage)
# local to the module, so that they never bind to the binary's copies or the other way round;
# only the entry point is exported.
add_library(facexfer_sfm_module MODULE module_entry.cpp)
set_target_properties(facexfer_sfm_module PROPERTIES OUTPUT_NAME facexfer_sfm PREFIX lib
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR} CXX_VISIBILITY_PRESET hidden)
target_link_libraries(facexfer_sfm_module PRIVATE facexfer_sfm facexfer_warnings)
target_link_options(facexfer_sfm_module PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
