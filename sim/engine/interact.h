/* interact.h - what the engine's ways for one vCPU to affect another
 * share: time stamps and the declared sets of who may change an object
 * (interact.c), used by the mailboxes (mailbox.c), boards and locks. */
#ifndef SIM_INTERACT_H
#define SIM_INTERACT_H

#include "sim_internal.h"

/* An interaction's time: clock, vCPU, sequence; readers see them in this
 * order (order.c). */
typedef struct {
    uint64_t t;
    int from;
    uint64_t seq;
} stamp;

stamp stamp_now(vcpu *v);
int stamp_less(const stamp *a, const stamp *b);
/* The reader's view: whether a stamp is visible to the calling vCPU now. */
int stamp_visible(const vcpu *r, uint64_t t, int from);
/* Adds cycles to a simulated vCPU's clock. */
void vcpu_charge(vcpu *v, uint64_t cycles);

/* Declared sets: who may change an object.
 *
 * A mailbox's parties (who posts to, takes from or asks it) or a board's
 * writers, declared before the run; none declared is everyone. A blocking
 * call on the object then waits only for the set (order_wait_among): what
 * it returns is made by the set alone, so nobody else can change it. Use
 * by a simulated vCPU outside the set fails the run, as it would break
 * that guarantee. */
typedef struct {
    int *ids; /* sorted, no repeats */
    int n;    /* 0: everyone */
} vcpu_set;

int set_declare(vcpu_set *s, const int *ids, int n);
int set_has(const vcpu_set *s, int id);
/* A simulated v may use the object only if it is in s. */
void set_check_member(vcpu *v, const vcpu_set *s, const char *what);

#endif
