add_library(facexfer_mapping_testing STATIC mapping_fixture.cpp)
target_link_libraries(facexfer_mapping_testing PUBLIC facexfer_testing facexfer_mapping facexfer_io
  PRIVATE facexfer_warnings)

facexfer_add_test(mapping_test
  SOURCES build_mapping_test.cpp
  LIBS facexfer_mapping_testing)
