/* calibrate.h - measuring the host into a machine config (host.ini), so
 * that simulated runs of the host can be checked against native ones. */
#ifndef RC_CALIBRATE_H
#define RC_CALIBRATE_H

#include <stdint.h>
#include <stdio.h>

#include "run.h"

typedef struct {
    long l1_bytes, l1_ways, l1_line_bytes;
    long l2_bytes, l2_ways, line_bytes, page_bytes;
    int l1_from_libc, l2_from_libc; /* 0: the C library did not report the cache; guessed */
    double local_ns, dram_ns, l1_hit_ns, l2_hit_ns, lock_ns, message_ns;
    /* streaming reads over 8 MB, where local_ns is measured: every core at
     * once, summed (the node's), and one core alone */
    double bandwidth_gbs, stream_gbs;
    /* between two cores (0 when there is one core): a line handed from one
     * to the other (half a ping-pong round trip), and a 256-byte message
     * the other core has just written, read */
    double handoff_ns, cross_message_ns;
    double cross_bulk_line_ns; /* a line of 64 KB the other core wrote, read in one pass */
    /* what a store to a line the L1 misses adds to a chase of loads that
     * do not depend on it: near 0 with a store buffer, an L2 hit without */
    double store_wait_ns;
    /* the most work (instructions at the core's full width) a chase over
     * 8 MB hides under a miss: the core's reorder window */
    double window_ns;
} host_memory;

typedef struct {
    uint64_t cycles[SIM_MAX_OPS];
} calib_costs;

/* This host in one line, so that two tables from two hosts can be told
 * apart: its CPU model (/proc/cpuinfo), cores, and the L1 data, L2 and
 * L3 sizes the C library reports (what calibrate reads). */
void calibrate_host_description(char *out, size_t n);

/* What this host's two cores pay to hand each other a line: alone (half a
 * round trip, *line_ns) and in a 64 KB buffer read in one pass (a line's
 * share, *bulk_line_ns). -1 with one core or where threads cannot be
 * pinned. The hypervisor's placement of the cores moves these 3x to 4x
 * from one hour to the next, so validate measures them in every round. */
int calibrate_handoff(double *line_ns, double *bulk_line_ns);

/* machine_text with [memory] key's value replaced by value (%.1f) and
 * its comment by comment; NULL when the file has no such key. */
char *calibrate_memory_text(const char *machine_text, const char *key, double value,
                            const char *comment);

/* Measures latency, L1 and L2 geometry and hit times, bandwidth, lock and message
 * costs of this host (a few seconds). */
int calibrate_memory(host_memory *hm);

/* A calibration case: its native time (seconds and events pooled over
 * its repetitions) and its simulated run on the current costs. */
typedef struct {
    const run_result *native, *sim;
} calib_case;
#define CALIB_MAX_CASES 8

/* Scales the ops so that each case's simulated seconds per event meet its
 * native ones, per component (an op belongs to the component where it
 * costs the most): one least-squares fit over all the cases at once, in
 * relative terms, each op held lightly to its value in start (the table
 * the passes began from) and never below a hundredth of its value now. Cases that use ops in different ratios tell them
 * apart: tiles of two sizes separate a component's per-call cost from
 * its per-event one, and the room's rays, Embree's alone, fix primary_ray
 * and shadow_ray where the teapot adds its Newton iterations. */
void calibrate_fit(const calib_case *cases, int ncases, double clock_hz, int nops,
                   const calib_costs *start, calib_costs *cc);

/* The cost table of the machine file at path (a cost of 0 read as 1, so
 * that a fit can scale it) and its clock; either may be NULL. */
int calibrate_costs_of(const char *path, calib_costs *cc, double *clock_hz, rc_err *err);

/* The Origin's cost table (cc, in its cycles) as the table a fit starts
 * from: an Origin cycle read as 0.1 ns of the host (the R12000's cycle is
 * 2.5 ns; a host core does an op some 25 times faster, an estimate that
 * only the first pass sees). The fit keeps the table's ratios where its
 * cases cannot tell two ops apart. */
void calibrate_start_costs(calib_costs *cc);

/* machine_text (a machine file) with each [costs] value of names[0..nops)
 * replaced by cc's, the rest (comments included) as it was; NULL when a
 * cost is not in the file. Caller frees. */
char *calibrate_costs_text(const char *machine_text, const calib_costs *cc,
                           const char *const *names, int nops);

/* The rates table calibrate and validate print: the header of the
 * components, then a row of one run's events per second per processor. */
void calibrate_print_header(FILE *out);
void calibrate_print_rates(FILE *out, const char *what, const run_result *r);

/* The fit's passes: every case (cases[k] on scenes[k], its native side
 * native[k]) simulated on the machine file at path, the costs cc fitted
 * to the natives and path's [costs] rewritten, three times; then one more
 * simulation to show where the fit landed. Each pass's rates are printed
 * to out. 0, or -1 with err. */
int calibrate_passes(const run_config *cases, scene *const *scenes, const run_result *native,
                     int n, const char *path, calib_costs *cc, FILE *out, rc_err *err);

/* Writes the machine config (through a temporary file and a rename). */
int calibrate_write(const char *path, const host_memory *hm, const calib_costs *cc,
                    const char *const *names, int nops, rc_err *err);

#endif
