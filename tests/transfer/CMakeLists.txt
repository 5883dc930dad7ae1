facexfer_add_test(transfer_test SOURCES transfer_test.cpp LIBS facexfer_transfer facexfer_io TIMEOUT 300)
facexfer_add_test(tv_smooth_test SOURCES tv_smooth_test.cpp LIBS facexfer_transfer facexfer_io TIMEOUT 300)
