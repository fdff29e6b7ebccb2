/* engine_config.h - the engine's tests' machine: one cycle a second, so
 * sim_now() reads cycles; one region and one op of a cycle. */
#ifndef RC_TEST_ENGINE_CONFIG_H
#define RC_TEST_ENGINE_CONFIG_H

#include <string.h>

#include "sim.h"

static const char *const regions[] = {"work", NULL};
static const char *const ops[] = {"unit", NULL};

static inline sim_config config(int vcpus, int host_threads, double duration)
{
    sim_config c;
    memset(&c, 0, sizeof c);
    c.vcpus = vcpus;
    c.host_threads = host_threads;
    c.duration = duration;
    c.region_names = regions;
    c.op_names = ops;
    c.clock_hz = 1.0;
    c.op_cycles[0] = 1;
    c.line_bytes = 128;
    c.message_cycles = 10;
    c.sync = SIM_EXACT;
    return c;
}

#endif
