/* dist/ins_dist_gather.h's round-robin gather, in one process: a stand-in exchange plays
 * the other ranks, filling their parts as they would have packed them. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ins_dist_gather.h"
#include "ins_test.h"

typedef struct {
    int ranks, me, n;
    size_t size;
    int calls;
} stand_in;

/* item i's bytes: i and its byte's place in it, so a misplaced byte shows */
static unsigned char pattern(size_t i, size_t b)
{
    return (unsigned char)(31 * i + b + 1);
}

static int other_ranks(void *ctx, void *buf, const size_t *counts, const size_t *offsets)
{
    stand_in *st = ctx;
    st->calls++;
    unsigned char *p = buf;
    size_t at = 0;
    for (int r = 0; r < st->ranks; r++) {
        size_t mine = 0;
        for (int i = r; i < st->n; i += st->ranks) mine++;
        ck_assert_uint_eq(counts[r], mine * st->size); /* rank after rank, each its items in order */
        ck_assert_uint_eq(offsets[r], at);
        at += counts[r];
        if (r == st->me) {
            for (size_t j = 0; j < mine; j++) /* this rank packed its own items */
                for (size_t b = 0; b < st->size; b++)
                    ck_assert_uint_eq(p[offsets[r] + j * st->size + b], pattern((size_t)r + j * (size_t)st->ranks, b));
            continue;
        }
        for (size_t j = 0; j < mine; j++)
            for (size_t b = 0; b < st->size; b++)
                p[offsets[r] + j * st->size + b] = pattern((size_t)r + j * (size_t)st->ranks, b);
    }
    return 0;
}

static void check_gather(int ranks, int me, int n, size_t size)
{
    stand_in st = {ranks, me, n, size, 0};
    ins_comm c = {me, ranks, other_ranks, &st};
    ins_set_comm(&c);
    unsigned char *items = malloc(size * (size_t)n);
    ck_assert_ptr_nonnull(items);
    memset(items, 0xEE, size * (size_t)n); /* what the other ranks' items must not stay */
    for (int i = me; i < n; i += ranks)
        for (size_t b = 0; b < size; b++) items[(size_t)i * size + b] = pattern((size_t)i, b);
    ins_dist_gather_round_robin(items, size, n);
    ins_set_comm(NULL);
    ck_assert_int_eq(st.calls, 1);
    for (int i = 0; i < n; i++)
        for (size_t b = 0; b < size; b++) ck_assert_uint_eq(items[(size_t)i * size + b], pattern((size_t)i, b));
    free(items);
}

START_TEST(round_robin_every_rank_gets_every_item)
{
    for (int me = 0; me < 3; me++) {
        check_gather(3, me, 7, 24); /* uneven shares: 3, 2, 2 */
        check_gather(3, me, 2, 5);  /* fewer items than ranks: rank 2 has none */
    }
    check_gather(2, 1, 1, 8);
}
END_TEST

START_TEST(one_rank_exchanges_nothing)
{
    stand_in st = {1, 0, 4, 4, 0};
    ins_comm c = {0, 1, other_ranks, &st};
    ins_set_comm(&c);
    int items[4] = {1, 2, 3, 4};
    ins_dist_gather_round_robin(items, sizeof *items, 4);
    ck_assert_int_eq(ins_dist_agree(INS_ERR_IO), INS_ERR_IO);
    ins_set_comm(NULL);
    ck_assert_int_eq(st.calls, 0);
    ck_assert(items[0] == 1 && items[3] == 4);
}
END_TEST

static Suite *gather_suite(void)
{
    Suite *s = suite_create("dist_gather");
    TCase *tc = tcase_create("gather");
    tcase_add_test(tc, round_robin_every_rank_gets_every_item);
    tcase_add_test(tc, one_rank_exchanges_nothing);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(gather_suite());
}
