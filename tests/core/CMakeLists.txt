facexfer_embed_shaders(facexfer_test_shaders ${CMAKE_CURRENT_SOURCE_DIR}/shaders/test_axpy.comp)
facexfer_add_test(core_test SOURCES core_test.cpp device_selection_test.cpp adjacency_test.cpp subdivide_test.cpp
  process_memory_test.cpp weld_test.cpp file_util_test.cpp
  LIBS facexfer_test_shaders)
