# facexfer_mapping: the mapping stage (DESIGN §3) on top of the compute core; facexfer_io for the
# mapping file's atomic write. No OpenCV or dlib.
file(GLOB FACEXFER_MAPPING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(facexfer_mapping STATIC ${FACEXFER_MAPPING_SOURCES})
target_link_libraries(facexfer_mapping PUBLIC facexfer_core facexfer_io PRIVATE facexfer_warnings)
# The carry's thin plates run ~10 times a target point (landmark_warp.h): -fno-math-errno lets
# sqrt be the instruction in their vector loops (as for the CPU reference's, top CMakeLists).
set_source_files_properties(landmark_warp.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math")
