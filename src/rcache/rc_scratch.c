/* rc_scratch.c - a vCPU's work space: what a loop over a tile's cloud or
 * pixels keeps beside it (see rc_internal.h). */
#include "rc_internal.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>

#include "grow.h"

/* one block: code, depth, x, y, each cap entries of 4 bytes */
static void scratch_lay_out(rc_scratch *s, int32_t *block, int cap)
{
    s->cap = cap;
    s->code = block;
    s->depth = (float *)(block + cap);
    s->x = block + 2 * (size_t)cap;
    s->y = block + 3 * (size_t)cap;
}

static pthread_key_t scratch_key;
static pthread_once_t scratch_once = PTHREAD_ONCE_INIT;

static void scratch_free(void *p)
{
    rc_scratch *s = p;
    free(s->code);
    free(s);
}

static void scratch_key_make(void)
{
    if (pthread_key_create(&scratch_key, scratch_free))
        abort();
}

/* This host thread's uncharged work space, with room for n points. */
static rc_scratch *thread_scratch(int n)
{
    pthread_once(&scratch_once, scratch_key_make);
    rc_scratch *s = pthread_getspecific(scratch_key);
    if (!s) {
        s = calloc(1, sizeof *s);
        if (!s || pthread_setspecific(scratch_key, s))
            abort();
    }
    if (n > s->cap) {
        size_t cap = (size_t)s->cap;
        int32_t *block = rc_or_abort(rc_grow(s->code, 16, (size_t)n, &cap, (size_t)n));
        assert(cap <= INT_MAX);
        scratch_lay_out(s, block, (int)cap);
    }
    return s;
}

/* The calling vCPU's work space, with room for n points. */
rc_scratch *rc_scratch_for(const rc_shared *sh, int n)
{
    int v = sim_vcpu_id();
    if (v >= 0 && v < sh->nscratch && sh->scratch[v].cap >= n)
        return &sh->scratch[v];
    return thread_scratch(n);
}

/* An access to the work space, charged when the model sees it. */
void rc_scratch_access(const rc_scratch *s, const void *p, size_t bytes, int write)
{
    assert(!s->charged || ((const char *)p >= (const char *)s->code &&
                           (const char *)p + bytes <= (const char *)s->code + (size_t)s->cap * 16));
    if (s->charged)
        sim_access(p, bytes, write);
}

/* in double: the host-memory check asks before any size is known to fit */
static double scratch_entries(double w, double h, double cap) { return fmax(cap, rc_pad_entries(w, h)); }

double rc_scratch_bytes(double w, double h, double cap) { return 16 * scratch_entries(w, h, cap); }

int rc_scratch_reserve(rc_shared *sh, int vcpus, int v, const rc_tile *t)
{
    assert(v >= 0 && v < vcpus && (!sh->scratch || sh->nscratch == vcpus));
    if (!sh->scratch) {
        sh->scratch = calloc((size_t)vcpus, sizeof *sh->scratch);
        if (!sh->scratch)
            return -1;
        sh->nscratch = vcpus;
    }
    int cap = (int)scratch_entries(t->w, t->h, t->cap); /* the run's check kept it small */
    int32_t *block = sim_alloc((size_t)cap * 16, v);
    if (!block)
        return -1;
    assert(!sh->scratch[v].code);
    scratch_lay_out(&sh->scratch[v], block, cap);
    sh->scratch[v].charged = 1;
    return 0;
}
