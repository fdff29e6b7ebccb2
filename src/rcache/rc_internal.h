/* rc_internal.h - what the render cache's files share and its users do
 * not: the per-vCPU work space (rc_scratch.c), the vector types and the
 * AVX2 choice of the vector passes (rc_project.c, rc_display_tile.c). */
#ifndef RC_INTERNAL_H
#define RC_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "rcache.h"

/* Four lanes of doubles, as GCC's vector extension: the same IEEE
 * operations in the same order as rc_project_with, so the outcome of
 * every point is bit for bit the scalar one on any x86-64 (-ffp-contract
 * = off keeps out fused multiply-adds); two SSE2 registers a vector, or
 * one AVX2 register. */
typedef double v4d __attribute__((vector_size(32)));
typedef int64_t v4q __attribute__((vector_size(32)));
typedef int32_t v4i __attribute__((vector_size(16)));
typedef uint32_t v4u __attribute__((vector_size(16)));
typedef float v4f __attribute__((vector_size(16)));

/* A loop with vectors has two copies, one compiled for AVX2, the other
 * for the baseline; both do the same IEEE operations in the same order
 * (no fused multiply-adds either way), so the same results. The AVX2 one
 * runs where the CPU has it: a test of the CPU, not an ifunc, which
 * sanitizers' runtimes refuse. Elsewhere the "AVX2" copy is a second
 * plain one, never called. */
#if defined(__x86_64__) && defined(__GNUC__)
#define AVX2_TARGET target("avx2")
static inline int use_avx2(void) { return __builtin_cpu_supports("avx2"); }
#else
#define AVX2_TARGET used
static inline int use_avx2(void) { return 0; }
#endif

/* One entry a point of the cloud being worked on: what a loop over the
 * cloud keeps beside it. One a vCPU, not one a tile, so that it stays in
 * the vCPU's cache: reserved for it in set-up through sim_alloc (the
 * model charges its lines as the vCPU's own memory), or else, for calls
 * outside a run and for vCPUs without one, one a host thread in host
 * memory that grows to the largest cloud met and is never charged. */
struct rc_scratch {
    int cap;
    int charged;       /* 1: sim_alloc'd, the model sees its accesses */
    int32_t *code;     /* projection: pixel in the tile, or a PJ_ outcome;
                        * compaction: a point's new index; display: the
                        * whole block, as rc_padded's cells and counts
                        * (no two of these nest) */
    float *depth;      /* projection: the depth the z-buffer would store */
    int32_t *x, *y;    /* projection: the image pixel of a leaving point */
};

/* The calling vCPU's work space, with room for n points. */
rc_scratch *rc_scratch_for(const rc_shared *sh, int n);
/* An access to the work space, charged when the model sees it. */
void rc_scratch_access(const rc_scratch *s, const void *p, size_t bytes, int write);
/* The 16-byte entries the display's padded tile takes (rc_display_tile.c). */
double rc_pad_entries(double w, double h);

#endif
