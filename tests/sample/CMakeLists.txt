# One Check suite per sample/ concern; sample_meshes.c makes the closed test meshes.
foreach(t IN ITEMS mesh tree frame cache open)
  ins_add_check_test(test_sample_${t} SOURCES test_sample_${t}.c sample_meshes.c
                     LIBS ins_sample m)
endforeach()
