/* PIN: exactly the identity at initialisation, and an exact inverse with random weights. */
#include <check.h>
#include <string.h>

#include "ins_test.h"
#include "testmodel.h"

START_TEST(identity_at_init)
{
    ins_model *m = test_model(INS_PRESET_SMALL, INS_VARIANT_INS, 1, 0);
    ins_rng r = {2};
    int n = ins_test_repeats(5000, 500);
    ins_real *x = malloc(sizeof(ins_real) * 3 * n), *y = malloc(sizeof(ins_real) * 3 * n), z[64];
    test_uniform(x, 3 * n, -2, 2, &r);
    test_uniform(z, 64, -3, 3, &r);
    ins_arena ar = {0};
    for (int which = 0; which < 2; which++) {
        ins_pin_forward(y, NULL, &ar, m->params, which ? &m->pin_d : &m->pin_c, z, x, n);
        ck_assert_msg(memcmp(x, y, sizeof(ins_real) * 3 * n) == 0, "PIN is not the identity at init");
    }
    ins_arena_free(&ar);
    free(x), free(y);
    ins_model_free(m);
}
END_TEST

static void check_inverse(ins_preset p, int n)
{
    ins_model *m = test_model(p, INS_VARIANT_INS, 3, 1);
    ins_rng r = {4};
    ins_real *x = malloc(sizeof(ins_real) * 3 * n), *y = malloc(sizeof(ins_real) * 3 * n);
    ins_real *back = malloc(sizeof(ins_real) * 3 * n), z[128];
    test_uniform(x, 3 * n, -1, 1, &r);
    test_uniform(z, 128, -1, 1, &r);
    ins_arena ar = {0};
    double max_err = 0, moved = 0;
    for (int s = 0; s < n; s += INS_TILE) {
        int len = n - s < INS_TILE ? n - s : INS_TILE;
        ins_arena_reset(&ar);
        ins_pin_forward(y + 3 * s, NULL, &ar, m->params, &m->pin_c, z, x + 3 * s, len);
        ins_pin_inverse(back + 3 * s, &ar, m->params, &m->pin_c, z, y + 3 * s, len);
    }
    for (int i = 0; i < 3 * n; i++) {
        max_err = fmax(max_err, fabs(back[i] - x[i]));
        moved = fmax(moved, fabs(y[i] - x[i]));
    }
    ck_assert_msg(moved > 0.05, "random PIN barely moves points (%g): the test would be empty", moved);
    ck_assert_msg(max_err < 1e-5, "max |H^-1(H(x)) - x| = %g over %d points", max_err, n);
    ins_arena_free(&ar);
    free(x), free(y), free(back);
    ins_model_free(m);
}

START_TEST(inverse_small) { check_inverse(INS_PRESET_SMALL, ins_test_repeats(100000, 2000)); }
END_TEST
/* fewer points: each is ~0.3M multiply-adds through 18 layers each way */
START_TEST(inverse_paper) { check_inverse(INS_PRESET_PAPER, ins_test_repeats(10000, 200)); }
END_TEST

int main(void)
{
    Suite *s = suite_create("PIN");
    TCase *tc = tcase_create("invertibility");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, identity_at_init);
    tcase_add_test(tc, inverse_small);
    tcase_add_test(tc, inverse_paper);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
