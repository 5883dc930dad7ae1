# Evaluation: the protocols and metrics of DESIGN §5 (library facexfer_eval).
file(GLOB FACEXFER_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(facexfer_eval STATIC ${FACEXFER_EVAL_SOURCES})
target_link_libraries(facexfer_eval PUBLIC facexfer_core PRIVATE facexfer_warnings)
foreach(lib facexfer_io facexfer_mapping facexfer_transfer)
  if(TARGET ${lib})
    target_link_libraries(facexfer_eval PUBLIC ${lib})
  endif()
endforeach()
