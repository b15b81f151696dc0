ins_add_check_test(test_train SOURCES test_train.c LIBS ins_train)
