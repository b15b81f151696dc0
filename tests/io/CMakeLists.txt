# One Check suite per io/ module.
ins_add_check_test(test_io_atomic SOURCES test_atomic.c LIBS ins_io)
ins_add_check_test(test_io_mesh SOURCES test_mesh.c LIBS ins_io)
ins_add_check_test(test_io_exr SOURCES test_exr.c LIBS ins_io ins::openexr)
ins_add_check_test(test_io_draco SOURCES test_draco.c LIBS ins_io)
ins_add_check_test(test_io_gltf SOURCES test_gltf.c LIBS ins_io)
