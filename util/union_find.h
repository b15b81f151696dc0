/* Union-find over uint32_t indices (the caller sets parent[i] = i), used wherever the tree
 * counts connected pieces: welding, mesh checks, charts, marching-cubes components.
 * Header-only: the parts that use it do not otherwise depend on one another. */
#ifndef INS_UNION_FIND_H
#define INS_UNION_FIND_H

#include <stddef.h>
#include <stdint.h>

/* The root of x's set, halving the path on the way. */
static inline uint32_t ins_uf_find(uint32_t *parent, uint32_t x)
{
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

/* Joins the sets of a and b. The lower root becomes the root, so the result does not depend
 * on the order of the joins: a set's root is its lowest index. */
static inline void ins_uf_union(uint32_t *parent, uint32_t a, uint32_t b)
{
    a = ins_uf_find(parent, a);
    b = ins_uf_find(parent, b);
    if (a != b)
        parent[a < b ? b : a] = a < b ? a : b;
}

#endif
