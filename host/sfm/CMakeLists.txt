# facexfer_sfm: the video-to-3D stage (CPU) and the dlib face detector it shares with
# `facexfer landmarks`. dlib's imported target puts its headers on the SYSTEM include path, so
# they stay outside our -Werror warnings. Add OpenCV here when the SfM sources need it.
find_package(dlib REQUIRED)

file(GLOB FACEXFER_SFM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(facexfer_sfm STATIC ${FACEXFER_SFM_SOURCES})
target_link_libraries(facexfer_sfm
  PUBLIC facexfer_core
  PRIVATE dlib::dlib facexfer_warnings)
