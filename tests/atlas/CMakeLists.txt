# One Check suite per atlas/ module.
ins_add_check_test(test_atlas_surface SOURCES test_surface.c LIBS ins_atlas m)
