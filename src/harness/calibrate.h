/* calibrate.h - measuring the host into a machine config (host.ini), so
 * that simulated runs of the host can be checked against native ones. */
#ifndef RC_CALIBRATE_H
#define RC_CALIBRATE_H

#include <stdint.h>

#include "run.h"

typedef struct {
    long l2_bytes, l2_ways, line_bytes, page_bytes;
    int l2_from_libc; /* 0: the C library did not report the cache; guessed */
    double local_ns, dram_ns, l2_hit_ns, bandwidth_gbs, lock_ns, message_ns;
    /* between two cores (0 when there is one core): a line handed from one
     * to the other (half a ping-pong round trip), and a 256-byte message
     * the other core has just written, read */
    double handoff_ns, cross_message_ns;
} host_memory;

typedef struct {
    uint64_t cycles[SIM_MAX_OPS];
} calib_costs;

/* Measures latency, L2 geometry and hit time, bandwidth, lock and message
 * costs of this host (a few seconds). */
int calibrate_memory(host_memory *hm);

/* Scales each component's ops so that the simulated run's seconds per
 * event meet the native run's (both of the same case). */
void calibrate_fit(const run_result *native, const run_result *sim, double clock_hz, int nops,
                   calib_costs *cc);

/* Writes the machine config (through a temporary file and a rename). */
int calibrate_write(const char *path, const host_memory *hm, const calib_costs *cc,
                    const char *const *names, int nops, rc_err *err);

#endif
