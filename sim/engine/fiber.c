/* fiber.c - user-level contexts: a stack of its own and the registers
 * saved on it, which a host thread switches into and out of without the
 * kernel.
 *
 * The switch is Boost.Context's fcontext (Debian's libboost-context), the
 * assembly that Boost's own fibers and coroutines stand on: callee-saved
 * registers pushed on the stack being left, the stack pointer swapped, a
 * few nanoseconds. glibc's swapcontext was tried first: it makes a
 * sigprocmask system call and saves the whole FPU environment on every
 * switch, 10-15% of a 511-renderer run's host time.
 *
 * The sanitizers keep state per stack (ASan its shadow and fake stacks,
 * TSan its per-thread clocks), so every switch is told to them through
 * their fiber interfaces; without that both would report nonsense. */
#define _GNU_SOURCE /* pthread_getattr_np */
#include "sim_internal.h"

#include <assert.h>
#include <pthread.h>
#include <sched.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/asan_interface.h>
#include <sanitizer/common_interface_defs.h>
#define FIBER_ASAN 1
#endif
#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#define FIBER_TSAN 1
#endif

/* Boost.Context's C entry points (boost/context/detail/fcontext.hpp,
 * which is C++): jump_fcontext saves the running context, resumes `to`
 * and hands it vp; what it returns, when something later resumes the
 * saver, is the context that did so and the vp it passed. */
typedef struct {
    void *fctx;
    void *data;
} fc_transfer;
extern fc_transfer jump_fcontext(void *to, void *vp);
extern void *make_fcontext(void *sp, size_t size, void (*fn)(fc_transfer));

/* The stack a vCPU runs on. Its program is the render cache's (Embree's
 * traversal and the Bezier patches' Newton steps included): no recursion
 * and no large arrays, a few KiB deep. 2 MiB leaves a wide margin and is
 * reserved, not committed (MAP_NORESERVE): only the pages touched cost
 * memory. A page below it is left unmapped, so an overflow faults
 * instead of writing over another fiber. */
#define FIBER_STACK_BYTES ((size_t)2 << 20)

/* What a switch hands the context it resumes: who left, to be saved. */
typedef struct {
    fiber *from, *to;
} hop;

/* On arriving in a context: the one left behind is saved from here on
 * (its fctx is the handle jump_fcontext returned), and the sanitizers
 * learn that the switch is complete. */
static fiber *arrived(fc_transfer t)
{
    const hop *h = t.data;
    fiber *from = h->from, *to = h->to;
    from->fctx = t.fctx;
    atomic_store_explicit(&from->saved, 1, memory_order_release);
#ifdef FIBER_ASAN
    __sanitizer_finish_switch_fiber(to->asan_fake, NULL, NULL);
#endif
    return to;
}

/* Leaves from for to: waits until to is saved (it may have been left on
 * another host thread a moment ago), tells the sanitizers, jumps. */
static void jump(fiber *from, fiber *to, int for_good)
{
    while (!atomic_load_explicit(&to->saved, memory_order_acquire))
        sched_yield();
    atomic_store_explicit(&to->saved, 0, memory_order_relaxed);
#ifdef FIBER_ASAN
    __sanitizer_start_switch_fiber(for_good ? NULL : &from->asan_fake, to->stack_lo,
                                   to->stack_bytes);
#else
    (void)for_good;
#endif
#ifdef FIBER_TSAN
    __tsan_switch_to_fiber(to->tsan, 0);
#endif
    hop h = {from, to};
    arrived(jump_fcontext(to->fctx, &h));
}

void fiber_of_thread(fiber *f)
{
    *f = (fiber){0};
    pthread_attr_t a;
    void *lo = NULL;
    size_t bytes = 0;
    if (pthread_getattr_np(pthread_self(), &a) == 0) {
        if (pthread_attr_getstack(&a, &lo, &bytes) != 0)
            lo = NULL, bytes = 0;
        pthread_attr_destroy(&a);
    }
    f->stack_lo = lo;
    f->stack_bytes = bytes;
    /* running, so not switchable to until it is left */
    atomic_init(&f->saved, 0);
#ifdef FIBER_TSAN
    f->tsan = __tsan_get_current_fiber();
#endif
}

static void fiber_entry(fc_transfer t)
{
    fiber *f = arrived(t);
    f->entry(f->arg);
    /* the entry leaves through fiber_exit and is never resumed */
    assert(!"a fiber's entry returned");
}

int fiber_new(fiber *f, void (*entry)(void *), void *arg)
{
    *f = (fiber){0};
    size_t page = (size_t)sysconf(_SC_PAGESIZE);
    size_t total = FIBER_STACK_BYTES + page;
    void *map = mmap(NULL, total, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE | MAP_STACK, -1, 0);
    if (map == MAP_FAILED)
        return -1;
    if (mprotect(map, page, PROT_NONE) != 0) {
        munmap(map, total);
        return -1;
    }
    f->map = map;
    f->map_bytes = total;
    f->stack_lo = (char *)map + page;
    f->stack_bytes = FIBER_STACK_BYTES;
    f->entry = entry;
    f->arg = arg;
    f->fctx = make_fcontext((char *)f->stack_lo + f->stack_bytes, f->stack_bytes, fiber_entry);
    atomic_init(&f->saved, 1);
#ifdef FIBER_TSAN
    f->tsan = __tsan_create_fiber(0);
#endif
    return 0;
}

void fiber_switch(fiber *from, fiber *to) { jump(from, to, 0); }

void fiber_exit(fiber *from, fiber *to)
{
    jump(from, to, 1);
    assert(!"an exited fiber was resumed");
    abort();
}

void fiber_free(fiber *f)
{
#ifdef FIBER_TSAN
    if (f->map && f->tsan)
        __tsan_destroy_fiber(f->tsan);
#endif
#ifdef FIBER_ASAN
    /* A fiber that left for good (fiber_exit) never unwound its frames,
     * so ASan's shadow of its stack still marks their redzones; the
     * shadow outlives the unmapping, and memory mapped there later (the
     * model's tags) would be reported as a stack overflow. */
    if (f->map)
        __asan_unpoison_memory_region(f->map, f->map_bytes);
#endif
    if (f->map)
        munmap(f->map, f->map_bytes);
    *f = (fiber){0};
}
