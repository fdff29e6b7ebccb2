/* sim.h - the only door between the application and the machine.
 *
 * Application code (src/) runs on virtual CPUs (vCPUs) and tells the
 * machine what it does through these calls: how much compute of which kind
 * (sim_compute), which memory it touches (sim_access), and every interaction
 * with another vCPU (mailboxes, boards, locks). The same application code
 * runs under two backends:
 *
 *   native     real host threads and the wall clock, a region's time
 *              scaled to the thread's CPU time; the calls only count.
 *   simulated  virtual clocks, charged by the cost table and a memory model
 *              (model/ provides the Origin's); the vCPUs are fibers that
 *              host_threads host threads switch between (engine/host.c).
 *
 * The interface knows nothing of points or tiles: the application names its
 * regions (components) and operation kinds when it starts a run. */
#ifndef RC_SIM_H
#define RC_SIM_H

#include <stddef.h>
#include <stdint.h>

#define SIM_MAX_VCPUS 1024
#define SIM_MAX_REGIONS 16
#define SIM_MAX_OPS 32

/* ---- running vCPUs ---- */

typedef struct sim_machine sim_machine;
typedef void (*sim_vcpu_fn)(int vcpu, void *arg);

enum { SIM_EXACT, SIM_QUANTUM };

/* One access, as sim/ describes it to the memory model. */
typedef struct {
    uint64_t vaddr, bytes;
    int write;
    int owner;       /* the allocation's owner hint (-1: none) */
    int home;        /* the node the memory is known to live on, or -1 to let
                      * the model's placement decide */
    int writer;      /* a message: its sender, who wrote it just before (-1: none) */
    int locked;      /* made while holding a lock: shared data in lock order */
    int reader;      /* shared memory: the vCPU that reads it while others write
                      * it (see sim_share), or -1 */
    uint64_t now;    /* the vCPU's clock, cycles */
    int region;      /* the region the vCPU is in (-1: none): for a model's own
                      * counts per region, never for a cost */
} sim_mem_op;

/* A memory model (model/ provides one): the cycles of an access, given
 * where the data lives. sim/ resolves host pointers to deterministic
 * virtual addresses (see sim_alloc) and asks the model. Every call is made
 * by the vCPU it names, on the host thread running it at the time. */
typedef struct {
    void *state;
    /* work_ahead: cycles of work the vCPU has charged (sim_compute) in its
     * region that no earlier access has hidden lines under yet; an
     * out-of-order CPU runs that work while lines are in flight, so the
     * model may hide lines behind the first under it. *hidden (never more than work_ahead) is what it
     * hid; the cycles returned are what is left to pay. */
    uint64_t (*access)(void *state, int vcpu, const sim_mem_op *op, uint64_t work_ahead,
                       uint64_t *hidden);
    /* vCPU `vcpu` learned (from a message) that `writer`, then on node
     * writer_node, wrote [vaddr, vaddr + bytes): its copies are stale */
    void (*written_by)(void *state, int vcpu, uint64_t vaddr, uint64_t bytes, int writer,
                       int writer_node);
    /* a system-call point of vCPU `vcpu` (the OS may migrate it) */
    void (*syscall)(void *state, int vcpu);
    /* the node vCPU `vcpu` runs on now (asked only by that vCPU) */
    int (*node_of)(void *state, int vcpu);
    /* optional (NULL: none): the hint of sim_prefetch, which must change
     * nothing the model computes */
    void (*prefetch)(void *state, int vcpu, uint64_t vaddr);
} sim_memory_model;

typedef struct {
    int vcpus;           /* vCPUs in the run, including any display vCPU */
    int host_threads;    /* host threads that may run vCPUs at once (0: host cores) */
    double duration;     /* seconds of the run's clock; sim_running() until then */
    const char *const *region_names; /* NULL-terminated, at most SIM_MAX_REGIONS */
    const char *const *op_names;     /* NULL-terminated, at most SIM_MAX_OPS */
    /* simulated runs only: */
    double clock_hz;                 /* target CPU cycles per second */
    uint64_t op_cycles[SIM_MAX_OPS]; /* cost of each op, by op_names index */
    uint64_t line_bytes;             /* flat memory placeholder: cycles per line touched */
    uint64_t line_cycles;
    uint64_t message_cycles;         /* posting one message */
    uint64_t lock_cycles;            /* acquiring a lock */
    int sync;                        /* SIM_EXACT or SIM_QUANTUM */
    uint64_t quantum;                /* window in cycles (SIM_QUANTUM) */
    const sim_memory_model *memory;  /* NULL: the flat placeholder for every access */
} sim_config;

/* Per-vCPU and per-region totals of a finished run. */
typedef struct {
    uint64_t events[SIM_MAX_REGIONS];
    double seconds[SIM_MAX_REGIONS]; /* time spent inside the region
                                      * (natively its share of the
                                      * thread's CPU time, cpu_share) */
    uint64_t invocations[SIM_MAX_REGIONS];
    uint64_t bytes_read, bytes_written;
    uint64_t messages_sent, lock_acquires;
    /* cycles the memory model charged (its own counters stay with it) */
    uint64_t memory_cycles;
    /* what each region was charged, for calibration: op counts and the
     * cycles of memory accesses made inside it */
    uint64_t region_ops[SIM_MAX_REGIONS][SIM_MAX_OPS];
    uint64_t region_memory_cycles[SIM_MAX_REGIONS];
    double busy_seconds; /* time not spent waiting */
    /* natively: times the host took the thread's core away (getrusage's
     * ru_nivcsw), and the share of its busy time it ran (CPU time over
     * busy wall time; the regions' seconds are scaled by it); simulated:
     * 0 and 1 */
    uint64_t involuntary_switches;
    double cpu_share;
} sim_vcpu_stats;

typedef struct {
    int vcpus;
    double elapsed;     /* seconds of the run's clock: the last vCPU's end */
    double host_seconds;
    int measured;       /* 1: measured on the host (native) */
    uint64_t end_cycles; /* simulated: the last vCPU's clock */
    sim_vcpu_stats *per_vcpu;
    char error[256];    /* why sim_run failed */
} sim_result;

/* native: host threads and the wall clock; the calls only count. */
sim_machine *sim_native_new(const sim_config *cfg);
/* simulated: every vCPU has a virtual clock in cycles, charged by the cost
 * table; interactions happen in virtual-time order (see sim/order.c). */
sim_machine *sim_simulated_new(const sim_config *cfg);
/* Runs fn(vcpu, arg) for every vCPU to completion. Returns 0, or -1 (the
 * reason in the result's error): a host thread could not be started, or
 * vCPUs were blocked forever on locks. */
int sim_run(sim_machine *m, sim_vcpu_fn fn, void *arg);
const sim_result *sim_result_of(const sim_machine *m);
void sim_free(sim_machine *m);

/* For watchdogs: the number of simulated runs started in this process and
 * the virtual clock (cycles) of the latest vCPU the scheduler let run.
 * While a simulated run makes progress one of the two changes; a run
 * whose virtual time has stopped leaves both where they are. */
void sim_progress(uint64_t *runs, uint64_t *cycles);
/* For a progress line: the virtual seconds that clock is at, and the
 * duration of the newest simulated run (both 0 before one starts). */
void sim_progress_seconds(double *reached, double *duration);

/* ---- calls made from inside a vCPU ---- */

double sim_now(void);      /* seconds on the calling vCPU's clock */
int sim_running(void);     /* 1 while sim_now() < duration */
void sim_sleep_until(double t); /* wait (idle) until the clock reads t */

void sim_compute(int op, uint64_t n);
void sim_access(const void *addr, size_t bytes, int write);
/* A hint that the caller will access the line of addr soon: the memory
 * model may start loading its own state for it (on a many-vCPU run that
 * state is cold on the host). It changes no clock, counter or result. */
void sim_prefetch(const void *addr);

/* A write to memory that vCPU owner holds dirty in its cache: it wrote
 * these lines last and nobody has read them since. The lines come from
 * owner's cache (an intervention), or are a hit in the caller's own cache
 * when owner is the caller. Where the caller cannot know this, sim_access
 * is the call. */
void sim_access_dirty(const void *addr, size_t bytes, int owner);

/* A region is a named span of work (a component); events are what the
 * metric counts (pixels, points, samples). Regions do not nest. */
void sim_region_begin(int region);
void sim_region_end(int region, uint64_t events);

/* The node the calling vCPU runs on now (it may have migrated), as the
 * memory model says; 0 natively, without a model or outside a vCPU. */
int sim_node(void);
/* The calling vCPU's number (0 to vcpus - 1), or -1 outside a run. */
int sim_vcpu_id(void);

/* Memory the machine may place: zeroed, and given a virtual address that
 * depends only on the order of allocations since the last
 * sim_memory_reset (never on host addresses), so a cache model sees the
 * same addresses in every run. owner is the vCPU expected to use it most,
 * or -1. Accesses to memory not allocated here cost the flat line rate. */
void *sim_alloc(size_t bytes, int owner);
void sim_release(void *p);
/* Sets the owner hint later (dplace-style placement, once it is known). */
void sim_place(void *p, int owner);
/* Marks memory that vCPU `reader` reads while other vCPUs write it (the
 * display's pixel array): a write by another vCPU must take the line from
 * the reader's cache, and the reader learns of such writes through
 * sim_access_written_by. Placement still follows the owner hint. */
void sim_share(void *p, int reader);
/* Starts a new address space: call before a run's first sim_alloc. */
void sim_memory_reset(void);
/* The virtual address space: sim_alloc's addresses lie below
 * SIM_ARENA_BASE(0), then vCPU v's own arena (its message buffers) of
 * SIM_ARENA_BYTES starts at SIM_ARENA_BASE(v). So every address of a run
 * of vcpus vCPUs is below SIM_VADDR_LIMIT(vcpus), and a memory model can
 * size its tags by it. */
#define SIM_ARENA_BYTES ((uint64_t)1 << 40)
#define SIM_ARENA_BASE(v) ((uint64_t)((v) + 2) * SIM_ARENA_BYTES)
#define SIM_VADDR_LIMIT(vcpus) SIM_ARENA_BASE(vcpus)

/* A system-call point (a display flush, an allocation): where the OS may
 * move the process to another CPU. */
void sim_syscall(void);

/* ---- interactions ---- */

/* A mailbox: many senders, one receiver; messages are delivered whole and
 * in (time, sender, sequence) order. Data is copied in, so the sender may
 * reuse its buffer. Posting never waits; taking waits (simulated) until no
 * vCPU can still post a message the taker should see (or take one first). */
typedef struct sim_mailbox sim_mailbox;
typedef struct sim_msg {
    struct sim_msg *next;
    int from;
    uint64_t stamp; /* the sender's clock when it posted (simulated) */
    uint64_t seq;   /* the sender's interaction count */
    uint64_t va;    /* where the message's buffer is, for the memory model */
    int home;       /* the node it was written on (-1 natively) */
    int owner;      /* the vCPU whose buffer it is, for reuse (-1: none) */
    size_t room;    /* the data it can hold */
    size_t bytes;   /* the data it holds */
    unsigned char data[];
} sim_msg;

sim_mailbox *sim_mailbox_new(void);
void sim_mailbox_free(sim_mailbox *mb);
/* Declares, before the run, that only vCPUs ids[0..n) (and set-up code)
 * post to, take from or ask mb: a take (or pending-bytes question) then
 * waits only until the others of them are past it, not every vCPU (the
 * lookahead of a known sender set; results are the same). A simulated
 * vCPU outside them that uses mb fails the run. 0, or -1: n < 1, an id
 * out of 0..SIM_MAX_VCPUS-1, or no memory. */
int sim_mailbox_parties(sim_mailbox *mb, const int *ids, int n);
void sim_post(sim_mailbox *mb, const void *data, size_t bytes);
/* The same without the copy: a message with room bytes of data for the
 * caller to fill, then posted (its first bytes of data, at most room) by
 * sim_post_msg, which takes it; one never posted goes to sim_msg_free. */
sim_msg *sim_msg_alloc(size_t room);
void sim_post_msg(sim_mailbox *mb, sim_msg *m, size_t bytes);
/* Takes every delivered message (a list, oldest first), or NULL. The
 * caller frees each with sim_msg_free. */
sim_msg *sim_take_all(sim_mailbox *mb);
/* The receiver reads a message's data: charged where the sender wrote it. */
void sim_access_msg(const sim_msg *m);
/* The receiver of m learned from it that m's sender wrote [addr, addr +
 * bytes) before posting: its own copies of those lines are stale, and its
 * next read of them comes from the sender's cache. */
void sim_access_written_by(const void *addr, size_t bytes, const sim_msg *m);
/* The same, learned some other way the caller is ordered by (a lock, a
 * list taken under one): vCPU writer, then on node writer_node, wrote
 * [addr, addr + bytes) last. A tile of the dynamic list that another
 * renderer worked on last is such memory. */
void sim_lines_written_by(const void *addr, size_t bytes, int writer, int writer_node);
/* Simulated, a message another vCPU posted goes back to its sender's
 * allocator: the caller is charged that allocator's line, taken from the
 * sender's cache, and a lock. */
void sim_msg_free(sim_msg *msg);
/* Messages posted and not yet taken (for accounting after a run). */
size_t sim_mailbox_pending_bytes(sim_mailbox *mb);

/* A board holds one latest value (the camera): readers see the newest. */
typedef struct sim_board sim_board;
sim_board *sim_board_new(size_t bytes);
void sim_board_free(sim_board *b);
/* Declares, before the run, that only vCPUs ids[0..n) (and set-up code)
 * write b: a read then waits only for them. A simulated vCPU outside them
 * that writes b fails the run. 0 or -1 as sim_mailbox_parties. */
int sim_board_writers(sim_board *b, const int *ids, int n);
void sim_board_write(sim_board *b, const void *data);
/* Copies the value out; returns its version (0 before the first write). */
uint64_t sim_board_read(sim_board *b, void *data);

/* Locks are granted in virtual-time order of the requests, in both sync
 * modes. A vCPU holding a lock may compute and post, but must not make a
 * blocking interaction (take, board read, another lock) before releasing
 * it: that is reported as an error. */
typedef struct sim_lock sim_lock;
sim_lock *sim_lock_new(void);
void sim_lock_free(sim_lock *l);
void sim_lock_acquire(sim_lock *l);
void sim_lock_release(sim_lock *l);

#endif
