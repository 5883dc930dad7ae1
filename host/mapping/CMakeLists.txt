# facexfer_mapping: the mapping stage (DESIGN §3) on top of the compute core; facexfer_io for the
# mapping file's atomic write. No OpenCV or dlib.
file(GLOB FACEXFER_MAPPING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(facexfer_mapping STATIC ${FACEXFER_MAPPING_SOURCES})
target_link_libraries(facexfer_mapping PUBLIC facexfer_core facexfer_io PRIVATE facexfer_warnings)
