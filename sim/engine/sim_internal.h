/* sim_internal.h - what the engine's files share: the machine, its vCPUs,
 * and the ordering primitives that interactions use. Not for src/. */
#ifndef RC_SIM_INTERNAL_H
#define RC_SIM_INTERNAL_H

#include <pthread.h>
#include <semaphore.h>
#include <setjmp.h>
#include <stdatomic.h>
#include <time.h>

#include "sim.h"

enum {
    V_READY,      /* may run as soon as it has a host thread token */
    V_RUNNING,    /* holds a token */
    V_WAIT_ORDER, /* at a blocking interaction, waiting for the others */
    V_WAIT_LOCK,  /* waiting for a lock's holder to release it */
    V_WAIT_SET,   /* at a blocking interaction, waiting for a set of others */
    V_DONE
};

/* Where a vCPU is while it does not run (order.c keeps one heap each):
 * ready for a token, waiting in window (quantum) or exact order, waiting
 * for a lock, waiting for the other parties of a mailbox or the writers
 * of a board (a set). */
enum { PARK_READY, PARK_QUANTUM, PARK_EXACT, PARK_LOCK, PARK_SET, PARK_KINDS };

typedef struct vcpu vcpu;

/* A user-level context (fiber.c): its own stack and, while it does not
 * run, its saved registers. */
typedef struct fiber {
    void *fctx;            /* where it was left (Boost.Context's handle) */
    _Atomic int saved;     /* fctx is complete: it may be switched to */
    void *map;             /* the stack's mapping with its guard page (NULL: a thread's own) */
    size_t map_bytes;
    void *stack_lo;        /* the stack's lowest address and size, for ASan */
    size_t stack_bytes;
    void *asan_fake;       /* ASan's fake stack while switched out */
    void *tsan;            /* TSan's handle of the context */
    void (*entry)(void *);
    void *arg;
} fiber;

/* A new fiber that runs entry(arg) when first switched to; entry must
 * leave through fiber_exit. -1 if its stack cannot be mapped. */
int fiber_new(fiber *f, void (*entry)(void *), void *arg);
/* The calling host thread's own context, to switch back to. */
void fiber_of_thread(fiber *f);
/* Saves the running context in from and runs to (waiting, if to was left
 * on another host thread a moment ago, until it is saved); returns when
 * something switches back to from. */
void fiber_switch(fiber *from, fiber *to);
/* As fiber_switch, for a from that never runs again. */
void fiber_exit(fiber *from, fiber *to) __attribute__((noreturn));
/* Unmaps a fiber's stack (not while it runs). */
void fiber_free(fiber *f);

/* A host thread that runs simulated vCPUs (host.c). */
typedef struct host_worker host_worker;

/* vCPUs by (clock, id), smallest first (vheap.c). A vCPU is in at most
 * one scheduling heap (its place: heap_pos) and one watchers heap (its
 * place: watch_pos); a watchers heap grows as it needs. */
typedef struct {
    vcpu **at;
    int n, cap;
    int watchers; /* the positions are watch_pos, not heap_pos */
} vheap;

int vheap_init(vheap *h, int cap);
/* An empty watchers heap, which allocates on its first push. */
void vheap_init_watchers(vheap *h);
void vheap_free(vheap *h);
void vheap_push(vheap *h, vcpu *v);
void vheap_remove(vheap *h, vcpu *v);
/* After the clock of v (in h) grew. */
void vheap_fix(vheap *h, vcpu *v);
vcpu *vheap_top(const vheap *h);
/* The smallest but one, or NULL. */
vcpu *vheap_second(const vheap *h);

/* A vCPU's last few memmap lookups (memmap.c): its own, not its host
 * thread's, because a thread runs hundreds of vCPUs in turn and their
 * lookups would push each other's out. 16: a renderer's visit of its
 * tiles touches more arrays than 8 (four a tile, two tiles or more, the
 * display's array), and with 8 a lookup missed 12% of the time. */
enum { MEMMAP_RECENT = 16 };
typedef struct {
    uintptr_t host;
    size_t bytes; /* 0: an empty entry */
    uint64_t va;
    int owner;
    int reader; /* see sim_share; -1: not shared */
} memmap_entry;
typedef struct {
    uint64_t gen; /* the map's generation they were taken at */
    /* each entry's host range, apart from the rest, so that a scan reads
     * four lines (bytes 0: empty) */
    uintptr_t host[MEMMAP_RECENT];
    size_t bytes[MEMMAP_RECENT];
    memmap_entry e[MEMMAP_RECENT];
    int next;
    int last; /* the entry found last: runs of accesses to one array are common */
} memmap_recent;

/* A vCPU's message buffers for reuse (msgpool.c): its class lists, which
 * only it touches, and those that receivers gave back, pushed atomically. */
enum { MSGPOOL_CLASSES = 18 }; /* 64 bytes to 8 MB */
typedef struct {
    sim_msg *free[MSGPOOL_CLASSES];
    int kept[MSGPOOL_CLASSES];
    _Atomic(sim_msg *) returned;
} msgpool;

/* A buffer of at least room bytes of data, v's own (v NULL: a plain one). */
sim_msg *msgpool_get(vcpu *v, size_t room);
/* Releases m from v: back to its owner's pool, or free() if it has none. */
void msgpool_put(vcpu *v, sim_msg *m);
/* Files m, one of v's own, in v's lists. */
void msgpool_keep(vcpu *v, sim_msg *m);
/* Frees every buffer v keeps (its run is over: nobody pushes). */
void msgpool_free(vcpu *v);

struct vcpu {
    struct sim_machine *m;
    int id;
    _Atomic uint64_t clock; /* cycles; UINT64_MAX once done */
    int state;              /* under m->lock */
    uint64_t wait_t;        /* the time of the pending blocking interaction */
    int wait_exact;         /* that wait is in exact order (a lock request) */
    fiber fib;              /* simulated: the context it runs in (host.c) */
    int queued;             /* in the machine's run queue, under m->lock */
    int active;             /* a worker runs it (or is about to), under m->lock */
    int fiber_ended;        /* its program and finish are over, under m->lock */
    uint64_t seq;           /* interactions made so far */
    int locks_held;
    int waiting_for;        /* V_WAIT_LOCK: the holder's id */
    sim_vcpu_stats *st;
    int region;
    uint64_t region_c0;     /* simulated: clock at region begin */
    uint64_t work_ahead;    /* simulated: work charged in the region that lines
                             * in flight may still hide (sim.h's access) */
    double region_s0;       /* native: wall time at region begin */
    double clock_cost;      /* native: what one reading of that clock adds */
    double cpu_s0;          /* native: the thread's CPU time at its start */
    uint64_t idle_cycles;
    double idle_seconds;
    jmp_buf abort_to;       /* where a vCPU goes when the run is aborted */
    int park;               /* its PARK_ heap while parked, -1 otherwise */
    int heap_pos;           /* its place in that heap, or in m->running */
    /* V_WAIT_SET: the vCPUs it waits for (a mailbox's parties or a board's
     * writers, owned by the object) and the one of them it watches now,
     * the earliest when it parked; in that one's watchers heap at
     * watch_pos */
    const int *wait_ids;
    int wait_nids;
    int watching;
    int watch_pos;
    vheap watchers;          /* the V_WAIT_SET vCPUs watching this one */
    _Atomic uint64_t poke_at; /* running: a clock at or past this pokes the scheduler */
    memmap_recent recent;     /* its last memmap lookups */
    msgpool pool;             /* its message buffers */
};

struct sim_machine {
    sim_config cfg;
    int simulated;
    uint64_t duration_cycles;
    vcpu *v;
    int n;
    pthread_mutex_t lock; /* scheduling state of all vCPUs */
    int host_threads;     /* vCPUs that may run on the host at once */
    int tokens_free;
    /* Simulated (host.c): the vCPUs granted a token (or, after a failure,
     * woken to leave) that no worker runs yet, oldest first, in a ring of
     * n; the workers; the idle ones (woken after the lock's release: a
     * thread woken while it is still held would only block on it again). */
    vcpu **runq;
    int runq_head, runq_n;
    _Atomic int runq_hint; /* runq_n, for a look without the lock */
    host_worker *workers;
    int nworkers;
    host_worker **idle;
    int nidle;
    int fibers_ended;
    /* Every vCPU not done is parked in one heap or in running (order.c);
     * both change only under the lock. */
    vheap parked[PARK_KINDS];
    vcpu **running;
    int nrunning, ndone;
    /* What a running vCPU reads without the lock (a sequence lock: odd
     * while the lock's holder changes them): the smallest parked (clock,
     * id) and the ids of the running vCPUs. */
    _Atomic uint64_t summary_seq;
    _Atomic uint64_t parked_min_clock;
    _Atomic int parked_min_id;
    _Atomic int summary_nrunning;
    _Atomic int *summary_running;
    int failed;
    struct timespec t0;
    sim_vcpu_fn fn;
    void *arg;
    sim_result result;
};

/* The calling vCPU, or NULL on a thread that is not one (set-up code). */
vcpu *sim_self(void);

/* Wall seconds since the run started. */
double sim_wall(const sim_machine *m);

/* Simulated: blocks the calling vCPU until no other vCPU can still make an
 * interaction that this one, at its current clock, must see (exact: all
 * others are later in (time, id) order; quantum: all others have reached
 * the start of this one's window). A no-op natively. */
void order_wait(vcpu *v);
/* As order_wait, but in exact (time, id) order whatever the sync mode:
 * locks need it to stay mutually exclusive and deterministic. */
void order_wait_exact(vcpu *v);
/* As order_wait, but only for the vCPUs ids[0..n) (v itself and ids not
 * in the machine left out): for an object that only they change, the
 * lookahead of its declared parties (sim_mailbox_parties,
 * sim_board_writers). n == 0 (none declared) is order_wait. */
void order_wait_among(vcpu *v, const int *ids, int n);
/* A simulated vCPU misused an interaction: the run fails with the
 * message, and v leaves its program. */
void order_refuse(vcpu *v, const char *fmt, ...) __attribute__((format(printf, 2, 3), noreturn));

/* Whether an interaction stamped (t, from) is visible to a reader at
 * (rt, reader) under the machine's sync mode. */
int order_visible(const sim_machine *m, uint64_t t, int from, uint64_t rt, int reader);

/* The smallest clock of any vCPU not done (UINT64_MAX if none). */
uint64_t order_min_clock(const sim_machine *m);

/* A stamp earlier than this is visible to every vCPU now and from now on:
 * the bound below which history (take records, board versions) may be
 * dropped. In quantum mode it is the start of the smallest clock's
 * window, not the clock itself. */
uint64_t order_seen_by_all(const sim_machine *m);

/* Scheduling, under m->lock: hands free tokens to the vCPUs that may run. */
void order_schedule(sim_machine *m);

/* The scheduler's own state of a machine's n vCPUs, all ready. */
int order_init(sim_machine *m);
void order_free(sim_machine *m);
/* Under m->lock: v's state changes (V_WAIT_ORDER takes v->wait_t and
 * v->wait_exact as set). */
void order_set_state(sim_machine *m, vcpu *v, int state);
/* Under m->lock: a parked v's clock moves to c (a lock granted at its
 * release). */
void order_set_clock(sim_machine *m, vcpu *v, uint64_t c);

/* Advances v's clock by memory cycles, counted for v and its region. */
void charge_memory(vcpu *v, uint64_t cycles);

/* What sim_progress reports (machine.c); order_schedule sets the grant. */
extern _Atomic uint64_t sim_runs_started, sim_last_grant;
/* The calling vCPU gives up its token and sleeps until it is RUNNING
 * again; m->lock is held on entry and on return. */
void order_park(vcpu *v);
/* Sleeps until v is RUNNING (or the run failed); m->lock is held on entry
 * and on return, and released while asleep. */
void order_sleep(vcpu *v);
/* Fails the run (deadlock, misuse): every vCPU leaves its program. */
void order_fail(sim_machine *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* ---- host.c: the host threads that run vCPUs ---- */

/* Runs every vCPU to its end: natively a thread each, simulated as fibers
 * on threads workers. -1 if nothing could be started. */
int host_run(sim_machine *m, int threads);
void host_free(sim_machine *m);
/* Under m->lock: v, parked, was granted a token; a worker will run it. */
void host_grant(sim_machine *m, vcpu *v);
/* Under m->lock: the run failed; every vCPU not running is woken to leave. */
void host_fail(sim_machine *m);
/* Under m->lock, from the running v: v leaves its worker until granted
 * again; returns once resumed, without the lock. */
void host_leave(vcpu *v);
/* Releases m->lock, then wakes the idle workers that queued vCPUs need.
 * Every release of m->lock goes through here. */
void host_unlock(sim_machine *m);

/* machine.c: a vCPU's life on whatever host context runs it (waits for
 * its first token, runs the program, finishes), and the calling thread's
 * vCPU as sim_self() reports it. */
void vcpu_live(vcpu *v);
void sim_set_self(vcpu *v);

/* The virtual address and owner hint of host pointer p, if it lies in
 * memory from sim_alloc (memmap.c); r is the looking vCPU's recent. */
int memmap_lookup(memmap_recent *r, const void *p, uint64_t *va, int *owner, int *reader);
/* The next address in vCPU vcpu's own arena (only that vCPU calls it). */
uint64_t memmap_arena(int id, uint64_t bytes);
/* The line of vCPU id's arena that stands for its allocator's state. */
uint64_t memmap_arena_state(int id);
/* A new mailbox's header line (the next in the run's order of making). */
uint64_t memmap_mailbox_line(void);

/* The flat cost of bytes the memory model cannot place: line_cycles per
 * line, by size alone (host addresses vary between runs). */
/* One access through v's memory model, hiding lines in flight under the
 * work v charged before it (machine.c). */
uint64_t model_access(vcpu *v, const sim_mem_op *op);

static inline uint64_t flat_cycles(const sim_machine *m, uint64_t bytes)
{
    uint64_t lb = m->cfg.line_bytes ? m->cfg.line_bytes : 1;
    return (bytes + lb - 1) / lb * m->cfg.line_cycles;
}

/* Adds cycles to the calling vCPU's clock (and pokes the scheduler when a
 * waiting vCPU may now be able to go on). */
void clock_advance(vcpu *v, uint64_t cycles);

/* The latest a sleep may wake: 2^62 cycles (over 300 years at 400 MHz),
 * far enough below the end of the clock that the work after it counts. */
#define SIM_MAX_SLEEP ((uint64_t)1 << 62)

#endif
