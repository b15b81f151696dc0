# One Check suite per mesher/ concern; mc_test_util.c holds the analytic fields.
foreach(t IN ITEMS tables shapes random field ops dense)
  ins_add_check_test(test_mesher_${t} SOURCES test_mc_${t}.c mc_test_util.c LIBS ins_mesher m)
endforeach()

# The committed case table is exactly what mesher/mc_gen_tables derives.
add_test(NAME test_mesher_tables_current
         COMMAND mc_gen_tables --check ${PROJECT_SOURCE_DIR}/mesher/mc_tables.h)
