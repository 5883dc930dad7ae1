add_library(facexfer_mapping_testing STATIC mapping_fixture.cpp)
target_link_libraries(facexfer_mapping_testing PUBLIC facexfer_testing facexfer_mapping facexfer_io
  PRIVATE facexfer_warnings)

facexfer_add_test(mapping_test
  SOURCES super_triangles_test.cpp classify_test.cpp knn_relabel_test.cpp project_test.cpp build_mapping_test.cpp mapping_io_test.cpp
  LIBS facexfer_mapping_testing)
