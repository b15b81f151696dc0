/* Scratch memory for one tile of work: a list of chunks, rewound between tiles so the
 * steady state allocates nothing, and never moved so handed-out pointers stay valid. */
#include "ins_impl.h"

#include <pthread.h>
#include <string.h>

#define CHUNK_MIN (1u << 18)  /* elements */

struct ins_chunk {
    ins_chunk *next;
    size_t cap, used;
    ins_real data[];
};

ins_real *ins_arena_alloc(ins_arena *a, size_t n)
{
    n = (n + 7) & ~(size_t)7;  /* keep every block 32/64-byte aligned */
    while (a->cur && a->cur->used + n > a->cur->cap) a->cur = a->cur->next;
    if (!a->cur) {
        size_t cap = n > CHUNK_MIN ? n : CHUNK_MIN;
        ins_chunk *c = aligned_alloc(64, (sizeof(ins_chunk) + cap * sizeof(ins_real) + 63) &
                                             ~(size_t)63);
        INS_ASSERT(c != NULL);
        c->next = NULL;
        c->cap = cap;
        c->used = 0;
        if (!a->head) a->head = c;
        else {
            ins_chunk *t = a->head;
            while (t->next) t = t->next;
            t->next = c;
        }
        a->cur = c;
    }
    ins_real *p = a->cur->data + a->cur->used;
    a->cur->used += n;
    return p;
}

ins_real *ins_arena_zalloc(ins_arena *a, size_t n)
{
    ins_real *p = ins_arena_alloc(a, n);
    memset(p, 0, n * sizeof(ins_real));
    return p;
}

void ins_arena_reset(ins_arena *a)
{
    for (ins_chunk *c = a->head; c; c = c->next) c->used = 0;
    a->cur = a->head;
}

void ins_arena_free(ins_arena *a)
{
    ins_chunk *c = a->head;
    while (c) {
        ins_chunk *n = c->next;
        free(c);
        c = n;
    }
    a->head = a->cur = NULL;
}

ins_arena_mark ins_arena_save(const ins_arena *a)
{
    ins_arena_mark m = {a->cur, a->cur ? a->cur->used : 0};
    return m;
}

void ins_arena_restore(ins_arena *a, ins_arena_mark m)
{
    if (!m.chunk) {
        ins_arena_reset(a);
        return;
    }
    for (ins_chunk *c = m.chunk->next; c; c = c->next) c->used = 0;
    m.chunk->used = m.used;
    a->cur = m.chunk;
}

/* One arena per thread, freed when the thread ends (OpenMP may retire pool threads). */
static pthread_key_t arena_key;
static pthread_once_t arena_once = PTHREAD_ONCE_INIT;

static void arena_destroy(void *p)
{
    ins_arena_free(p);
    free(p);
}

static void arena_key_make(void)
{
    INS_ASSERT(pthread_key_create(&arena_key, arena_destroy) == 0);
}

ins_arena *ins_thread_arena(void)
{
    pthread_once(&arena_once, arena_key_make);
    ins_arena *a = pthread_getspecific(arena_key);
    if (!a) {
        a = calloc(1, sizeof *a);
        INS_ASSERT(a != NULL && pthread_setspecific(arena_key, a) == 0);
    }
    return a;
}
