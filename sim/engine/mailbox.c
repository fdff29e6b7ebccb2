/* mailbox.c - mailboxes: messages from one vCPU to another, taken in the
 * order of their time stamps (see interact.c and order.c). */
#include "interact.h"
#include "grow.h"

#include <assert.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    stamp posted, taken;
    size_t bytes;
} take_record;

#define MB_SEEN 8

/* A message in a mailbox, or one a take got: its stamp and size beside
 * it, so that a take and a pending-bytes query read one array and never
 * the messages, whose headers are scattered over the host's memory and
 * cold (a frameless display takes some 10^5 at once, and a walk down a
 * list of them waited on each miss in turn). */
typedef struct {
    stamp s;
    size_t bytes;
    sim_msg *m;
} queued_msg;

struct sim_mailbox {
    pthread_mutex_t mu;
    queued_msg *q; /* not yet taken, in host arrival order */
    int nq, capq;
    /* nq, for a native take to see an empty box without the lock: the
     * lock's line is written by whoever took or posted last, very often
     * the other renderer of a tile that moved, and a native tile visit
     * takes from an empty inbox nearly every time (173,000 takes a
     * second to 767 messages on the 128x128 teapot turning with two
     * renderers, dynamic tiles: 265 ns a take with the lock). */
    _Atomic int queued;
    /* Simulated: the header line's address, and who wrote it last (a
     * post that a take has since taken, or a take that took something),
     * by stamp; writer -1: nobody yet. */
    uint64_t line;
    stamp last_write;
    int last_writer, last_node; /* the node it wrote from, then */
    /* vCPUs that have read the line since that write: it is in their
     * caches, shared, and their next empty take hits it (a full list
     * leaves the rest to pay the transfer again) */
    int seen[MB_SEEN];
    int nseen;
    size_t untaken_bytes;
    take_record *log;     /* taken messages, for pending-bytes queries */
    int nlog, caplog;
    int prune_at;         /* log length that starts the next pruning */
    vcpu_set parties;
};

sim_mailbox *sim_mailbox_new(void)
{
    sim_mailbox *mb = calloc(1, sizeof *mb);
    if (mb) {
        pthread_mutex_init(&mb->mu, NULL);
        mb->prune_at = 256;
        mb->line = memmap_mailbox_line();
        mb->last_writer = -1;
        mb->last_node = -1;
    }
    return mb;
}

void sim_mailbox_free(sim_mailbox *mb)
{
    if (!mb)
        return;
    for (int i = 0; i < mb->nq; i++)
        free(mb->q[i].m);
    free(mb->q);
    free(mb->log);
    free(mb->parties.ids);
    pthread_mutex_destroy(&mb->mu);
    free(mb);
}

int sim_mailbox_parties(sim_mailbox *mb, const int *ids, int n)
{
    return set_declare(&mb->parties, ids, n);
}

sim_msg *sim_msg_alloc(size_t room)
{
    sim_msg *m = msgpool_get(sim_self(), room);
    m->bytes = room;
    /* not posted yet: nobody's buffer (sim_msg_free charges a buffer it
     * gives back to another vCPU's allocator by these) */
    m->next = NULL;
    m->from = -1;
    m->home = -1;
    m->va = 0;
    return m;
}

/* Stamps m (bytes of it filled) and puts it in mb: v's post, checked. */
static void post(vcpu *v, sim_mailbox *mb, sim_msg *m, size_t bytes)
{
    assert(bytes <= m->room); /* no more than its room */
    stamp s = stamp_now(v);
    m->next = NULL;
    m->from = s.from;
    m->stamp = s.t;
    m->seq = s.seq;
    m->bytes = bytes;
    m->va = 0;
    m->home = -1;
    uint64_t copy_cycles = 0;
    if (v && v->m->simulated && v->m->cfg.memory) {
        /* The buffer is the sender's: it lives on the sender's node, at an
         * address from the sender's own arena (deterministic). */
        const sim_memory_model *mm = v->m->cfg.memory;
        m->va = memmap_arena(v->id, bytes);
        m->home = mm->node_of(mm->state, v->id);
        sim_mem_op op = {.vaddr = m->va, .bytes = bytes, .write = 1, .owner = v->id,
                         .home = m->home, .writer = -1, .locked = 0, .reader = -1,
                         .now = atomic_load(&v->clock), .region = v->region};
        copy_cycles = model_access(v, &op);
    }
    pthread_mutex_lock(&mb->mu);
    RC_GROW_OR_ABORT(mb->q, mb->nq, mb->capq, 64);
    mb->q[mb->nq++] = (queued_msg){s, bytes, m};
    mb->untaken_bytes += bytes;
    atomic_store_explicit(&mb->queued, mb->nq, memory_order_release);
    pthread_mutex_unlock(&mb->mu);
    /* Only now may the clock move on: a reader that sees this vCPU past
     * the stamp relies on the message being in the box already. */
    if (v) {
        v->st->messages_sent++;
        vcpu_charge(v, v->m->cfg.message_cycles);
        if (copy_cycles)
            charge_memory(v, copy_cycles);
    }
}

void sim_post(sim_mailbox *mb, const void *data, size_t bytes)
{
    vcpu *v = sim_self();
    set_check_member(v, &mb->parties, "mailbox");
    sim_msg *m = sim_msg_alloc(bytes);
    memcpy(m->data, data, bytes);
    post(v, mb, m, bytes);
}

void sim_post_msg(sim_mailbox *mb, sim_msg *m, size_t bytes)
{
    vcpu *v = sim_self();
    set_check_member(v, &mb->parties, "mailbox");
    post(v, mb, m, bytes);
}

void sim_access_msg(const sim_msg *m)
{
    vcpu *v = sim_self();
    if (!v)
        return;
    v->st->bytes_read += m->bytes;
    if (!v->m->simulated || !m->bytes)
        return;
    const sim_memory_model *mm = v->m->cfg.memory;
    uint64_t cycles;
    if (mm && m->home >= 0) {
        sim_mem_op op = {.vaddr = m->va, .bytes = m->bytes, .write = 0, .owner = m->from,
                         .home = m->home, .writer = m->from, .locked = 0, .reader = -1,
                         .now = atomic_load(&v->clock), .region = v->region};
        cycles = model_access(v, &op);
    } else {
        cycles = flat_cycles(v->m, m->bytes);
    }
    charge_memory(v, cycles);
}

void sim_access_written_by(const void *addr, size_t bytes, const sim_msg *m)
{
    sim_lines_written_by(addr, bytes, m->from, m->home);
}

void sim_lines_written_by(const void *addr, size_t bytes, int writer, int writer_node)
{
    vcpu *v = sim_self();
    if (!v || !v->m->simulated || !bytes || writer_node < 0 || writer < 0)
        return;
    const sim_memory_model *mm = v->m->cfg.memory;
    uint64_t va;
    int owner, reader;
    if (mm && mm->written_by && memmap_lookup(&v->recent, addr, &va, &owner, &reader))
        mm->written_by(mm->state, v->id, va, bytes, writer, writer_node);
}

static int taken_cmp(const void *a, const void *b)
{
    const stamp *x = &((const queued_msg *)a)->s, *y = &((const queued_msg *)b)->s;
    return stamp_less(x, y) ? -1 : stamp_less(y, x) ? 1 : 0;
}

/* Merges the sorted runs a[0..na) and b[0..nb) into out, a first on a tie
 * (so that equal stamps keep their order, as a stable sort does). */
static void merge_runs(const queued_msg *a, size_t na, const queued_msg *b, size_t nb,
                       queued_msg *out)
{
    size_t i = 0, j = 0, k = 0;
    while (i < na && j < nb)
        out[k++] = stamp_less(&b[j].s, &a[i].s) ? b[j++] : a[i++];
    while (i < na)
        out[k++] = a[i++];
    while (j < nb)
        out[k++] = b[j++];
}

/* Puts got[0..n) in stamp order. Each sender's messages arrive in its own
 * stamp order (it posts them one after another), so they are put sender by
 * sender, keeping that order, and the senders' runs merged two at a time:
 * n log k steps for k senders, where a frameless display takes some 10^5
 * messages from 31 senders at once. The order is the same as a sort's:
 * stamps differ but for set-up posts, which keep their arrival order
 * either way. */
static void order_by_stamp(queued_msg *got, size_t n)
{
    int hi = -1;
    for (size_t i = 0; i < n; i++)
        hi = got[i].s.from > hi ? got[i].s.from : hi;
    size_t nb = (size_t)hi + 2; /* senders -1..hi */
    size_t *start = calloc(nb + 1, sizeof *start);
    queued_msg *tmp = malloc(n * sizeof *tmp);
    if (!start || !tmp)
        abort();
    for (size_t i = 0; i < n; i++)
        start[got[i].s.from + 2]++;
    for (size_t b = 1; b <= nb; b++)
        start[b] += start[b - 1];
    /* start[b] is where sender b - 1's run begins; fill, then each is
     * start[b]..start[b + 1] */
    size_t *fill = malloc(nb * sizeof *fill);
    if (!fill)
        abort();
    memcpy(fill, start, nb * sizeof *fill);
    for (size_t i = 0; i < n; i++)
        tmp[fill[got[i].s.from + 1]++] = got[i];
    free(fill);
    size_t k = 0; /* the runs, as their starts, and their end at start[k] */
    for (size_t b = 0; b < nb; b++) {
        if (start[b + 1] == start[b])
            continue;
#ifndef NDEBUG
        for (size_t i = start[b] + 1; i < start[b + 1]; i++)
            assert(!stamp_less(&tmp[i].s, &tmp[i - 1].s)); /* a sender's posts, in its order */
#endif
        start[k++] = start[b];
    }
    start[k] = n;
    queued_msg *src = tmp, *dst = got;
    while (k > 1) {
        size_t m = 0;
        for (size_t r = 0; r < k; r += 2) {
            size_t a = start[r], b = r + 1 < k ? start[r + 1] : n;
            size_t e = r + 2 <= k ? start[r + 2] : n;
            if (r + 1 < k)
                merge_runs(&src[a], b - a, &src[b], e - b, &dst[a]);
            else
                memcpy(&dst[a], &src[a], (e - a) * sizeof *dst);
            start[m++] = a;
        }
        start[m] = n;
        k = m;
        queued_msg *t = src;
        src = dst, dst = t;
    }
    if (src != got)
        memcpy(got, src, n * sizeof *got);
    free(start);
    free(tmp);
}

/* Drops take records every vCPU already sees (stamped before seen). The
 * log is in the order of the takes, which is their stamps' order (each
 * take waited for every earlier one; in quantum mode, their windows'), so
 * those records are a prefix, and seen is a window start or a clock: the
 * scan stops at the first record it keeps. */
static void prune_log(sim_mailbox *mb, uint64_t seen)
{
    int k = 0;
    while (k < mb->nlog && mb->log[k].taken.t < seen)
        k++;
    memmove(mb->log, mb->log + k, (size_t)(mb->nlog - k) * sizeof *mb->log);
    mb->nlog -= k;
    /* next when the log has doubled: each record is moved O(1) times */
    mb->prune_at = mb->nlog > 128 ? 2 * mb->nlog : 256;
}

static void log_take(const sim_machine *mc, sim_mailbox *mb, const queued_msg *e, stamp taken)
{
    /* the takes come in stamp order (see prune_log), window order at least */
    assert(mb->nlog == 0 ||
           (mc->cfg.sync == SIM_QUANTUM
                ? mb->log[mb->nlog - 1].taken.t / mc->cfg.quantum <= taken.t / mc->cfg.quantum
                : mb->log[mb->nlog - 1].taken.t <= taken.t));
    RC_GROW_OR_ABORT(mb->log, mb->nlog, mb->caplog, 64);
    take_record *r = &mb->log[mb->nlog++];
    r->posted = e->s;
    r->taken = taken;
    r->bytes = e->bytes;
}

/* Under mb's lock, a simulated take that got k messages: the box's
 * header line was written last by the latest of the last take and the
 * posts it got (a post it does not see is later than the take, by
 * order_wait_among, and cannot have been first). The take reads the
 * line, and writes it if it took anything: from the last writer's cache
 * when that is another vCPU, on the node the writer wrote from (a post's
 * m->home; a vCPU may have migrated since), unless this vCPU has read
 * it since that write and no post came after (then it is shared in its
 * cache, and an empty take hits it, as a native one reads it shared).
 * Sets *writer (-1: this vCPU, none, or held) and *node for
 * box_line_access, and records the take as the
 * last write. */
static int box_seen_by(const sim_mailbox *mb, int id)
{
    for (int i = 0; i < mb->nseen; i++)
        if (mb->seen[i] == id)
            return 1;
    return 0;
}

static void box_line_writer(vcpu *v, sim_mailbox *mb, const queued_msg *got, int k, stamp now,
                            int *writer, int *node)
{
    const sim_memory_model *mm = v->m->cfg.memory;
    stamp last = mb->last_write;
    int w = mb->last_writer, n = mb->last_node, newer_post = 0;
    for (int i = 0; i < k; i++)
        if (got[i].s.from >= 0 && (w < 0 || stamp_less(&last, &got[i].s))) {
            last = got[i].s;
            w = got[i].s.from;
            n = got[i].m->home;
            newer_post = 1;
        }
    /* read since the last write, and no post since: still in our cache */
    int held = !newer_post && box_seen_by(mb, v->id);
    int here = mm->node_of(mm->state, v->id);
    if (k > 0) {
        mb->last_write = now;
        mb->last_writer = v->id;
        mb->last_node = here;
        mb->nseen = 0;
    }
    if (!box_seen_by(mb, v->id) && mb->nseen < MB_SEEN)
        mb->seen[mb->nseen++] = v->id;
    *writer = w == v->id || n < 0 || held ? -1 : w;
    *node = *writer >= 0 ? n : here;
}

/* The take's access to the header line (outside the lock: the model
 * keeps its own state safe). */
static void box_line_access(vcpu *v, const sim_mailbox *mb, int writer, int node, int write)
{
    const sim_memory_model *mm = v->m->cfg.memory;
    if (writer >= 0 && mm->written_by)
        mm->written_by(mm->state, v->id, mb->line, 1, writer, node);
    sim_mem_op op = {.vaddr = mb->line, .bytes = 1, .write = write,
                     .owner = writer >= 0 ? writer : v->id, .home = node, .writer = -1,
                     .locked = 0, .reader = -1, .now = atomic_load(&v->clock),
                     .region = v->region};
    charge_memory(v, model_access(v, &op));
}

sim_msg *sim_take_all(sim_mailbox *mb)
{
    vcpu *v = sim_self();
    int simulated = v && v->m->simulated;
    set_check_member(v, &mb->parties, "mailbox");
    if (simulated)
        order_wait_among(v, mb->parties.ids, mb->parties.n);
    else if (atomic_load_explicit(&mb->queued, memory_order_acquire) == 0)
        return NULL; /* natively every message is visible: none is there */
    stamp now = stamp_now(v);
    pthread_mutex_lock(&mb->mu);
    /* what it sees to got, the rest kept in their order */
    queued_msg *got = NULL;
    int k = 0, capgot = 0, kept = 0;
    for (int i = 0; i < mb->nq; i++) {
        const queued_msg e = mb->q[i];
        if (stamp_visible(v, e.s.t, e.s.from)) {
            RC_GROW_OR_ABORT(got, k, capgot, 64);
            got[k++] = e;
            mb->untaken_bytes -= e.bytes;
            if (simulated)
                log_take(v->m, mb, &e, now);
        } else {
            mb->q[kept++] = e;
        }
    }
    mb->nq = kept;
    atomic_store_explicit(&mb->queued, kept, memory_order_relaxed);
    int line_model = simulated && v->m->cfg.memory, writer = -1, node = -1;
    if (line_model)
        box_line_writer(v, mb, got, k, now, &writer, &node);
    if (k == 0) { /* nothing visible: the box is as it was */
        pthread_mutex_unlock(&mb->mu);
        if (line_model)
            box_line_access(v, mb, writer, node, 0);
        return NULL;
    }
    if (simulated && mb->nlog > mb->prune_at)
        prune_log(mb, order_seen_by_all(v->m));
    pthread_mutex_unlock(&mb->mu);
    if (line_model)
        box_line_access(v, mb, writer, node, 1);
    /* Host arrival order is an accident; the stamp order is not. */
    size_t n = (size_t)k;
    if (n < 32) /* a few (a tile's inbox): not worth the merge's three arrays */
        qsort(got, n, sizeof *got, taken_cmp);
    else
        order_by_stamp(got, n);
    for (size_t i = 0; i + 1 < n; i++)
        got[i].m->next = got[i + 1].m;
    got[n - 1].m->next = NULL;
    sim_msg *first = got[0].m;
    free(got);
    return first;
}

/* A buffer that another vCPU allocated goes back to that vCPU's
 * allocator, whose state (its free list, the first line of its arena)
 * the sender's own allocations keep dirty in its cache: the line is taken
 * from there, three legs, under the allocator's lock. The next free
 * takes it again (the sender has allocated since, as a rule). */
static void free_elsewhere(vcpu *v, const sim_msg *m)
{
    const sim_memory_model *mm = v->m->cfg.memory;
    uint64_t line = memmap_arena_state(m->from);
    if (mm->written_by)
        mm->written_by(mm->state, v->id, line, 1, m->from, m->home);
    sim_mem_op op = {.vaddr = line, .bytes = 1, .write = 1, .owner = m->from, .home = m->home,
                     .writer = -1, .locked = 0, .reader = -1, .now = atomic_load(&v->clock),
                     .region = v->region};
    charge_memory(v, model_access(v, &op));
    vcpu_charge(v, v->m->cfg.lock_cycles);
}

void sim_msg_free(sim_msg *msg)
{
    vcpu *v = msg ? sim_self() : NULL;
    if (v && v->m->simulated && v->m->cfg.memory && msg->home >= 0 && msg->from >= 0 &&
        msg->from != v->id)
        free_elsewhere(v, msg);
    if (msg)
        msgpool_put(v, msg);
}

size_t sim_mailbox_pending_bytes(sim_mailbox *mb)
{
    vcpu *v = sim_self();
    if (!v || !v->m->simulated) {
        pthread_mutex_lock(&mb->mu);
        size_t n = mb->untaken_bytes;
        pthread_mutex_unlock(&mb->mu);
        return n;
    }
    set_check_member(v, &mb->parties, "mailbox");
    order_wait_among(v, mb->parties.ids, mb->parties.n);
    size_t n = 0;
    pthread_mutex_lock(&mb->mu);
    for (int i = 0; i < mb->nq; i++)
        if (stamp_visible(v, mb->q[i].s.t, mb->q[i].s.from))
            n += mb->q[i].bytes;
    /* taken, but by a take this vCPU cannot see yet: still pending */
    for (int i = 0; i < mb->nlog; i++) {
        const take_record *r = &mb->log[i];
        if (stamp_visible(v, r->posted.t, r->posted.from) && !stamp_visible(v, r->taken.t, r->taken.from))
            n += r->bytes;
    }
    pthread_mutex_unlock(&mb->mu);
    return n;
}
