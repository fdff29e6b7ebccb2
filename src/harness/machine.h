/* machine.h - a machine file (configs/machines/NAME.ini) behind an opaque
 * handle: its clock, its cost table and its memory system. This is the one
 * file of src/ that sees model/: the rest of rcsim knows a machine by what
 * this interface says, and a run's memory statistics by their names. */
#ifndef RC_MACHINE_H
#define RC_MACHINE_H

#include <stdint.h>

#include "err.h"
#include "keydoc.h"
#include "sim.h"

typedef struct run_machine run_machine;


/* Host memory a run may use for what it models and records (the caches'
 * tags, the kept frames, its own arrays): refused up front beyond this. */
#define MACHINE_MAX_MODEL_BYTES 8e9

/* Reads and checks a machine file: every key within its physical range,
 * each estimate's range (written "VALUE [LOW, HIGH]") holding its value
 * inside that physical range, and the keys that combine (sets, pages
 * against lines, CPUs against nodes). NULL on error, with the file, line
 * and key in err. */
run_machine *machine_load(const char *path, rc_err *err);
void machine_free(run_machine *m);

/* An estimate of a machine file and its range: what rcsim sensitivity
 * varies, one at a time, to each end. */
#define MACHINE_MAX_RANGES 64
typedef struct {
    char section[16];
    char key[48];
    int line; /* of the machine file */
    double value, lo, hi;
} machine_range;
int machine_range_count(const run_machine *m);
const machine_range *machine_range_at(const run_machine *m, int i);

/* v brought within the range a machine file may give section.key (for
 * writers of machine files: calibrate). */
double machine_key_clamp(const char *section, const char *key, double v);
/* The range a machine file may give section.key ([costs] keys: whole
 * cycles), and whether it must be whole; -1 for a key machine files do
 * not have. */
int machine_key_range(const char *section, const char *key, double *lo, double *hi,
                      int *integer);
/* Every key of a machine file, [costs] too, as rcsim keys prints it, into
 * out (at most max); returns how many there are. */
int machine_key_docs(key_doc *out, int max);

const char *machine_name(const run_machine *m);
int machine_cpus(const run_machine *m);
/* Its nodes, the node a vCPU starts a run on, and the router hops between
 * two nodes (for the locality scheduler's lists). */
int machine_nodes(const run_machine *m);
int machine_node_of_vcpu(const run_machine *m, int vcpu);
int machine_hops(const run_machine *m, int node_a, int node_b);
/* Host bytes the model's caches need for a run of vcpus vCPUs. */
double machine_model_bytes(const run_machine *m, int vcpus);
/* The clock, the cost table and the flat memory costs, as sim/ takes them
 * (the memory model is attached by machine_attach). */
void machine_sim_config(const run_machine *m, sim_config *sc);

/* The memory model's statistics a vCPU: how many, and their names (the
 * vcpus table's columns), in the order machine_stats gives them. */
#define MACHINE_STAT_MAX 16
int machine_stat_count(void);
const char *machine_stat_name(int i);

/* The machine's memory model for one simulated run of sc->vcpus vCPUs
 * (placement, migration and seed are the run's): sets sc->memory, which
 * stays valid until machine_detach. NULL when out of memory. */
typedef struct machine_run machine_run;
machine_run *machine_attach(const run_machine *m, int placement, int migration, uint64_t seed,
                            sim_config *sc);
/* vCPU v's statistics after the run, machine_stat_count() of them. */
void machine_stats(const machine_run *r, int v, uint64_t *out);
/* vCPU v's L1 and L2 misses in region (sim_mem_op.region), as a cache
 * simulator counts them (memory.h's mem_stats). */
void machine_region_misses(const machine_run *r, int v, int region, uint64_t *l1, uint64_t *l2);
/* The geometry of cache level 1 or 2 (bytes, ways, line bytes). */
void machine_cache_geometry(const run_machine *m, int level, uint64_t *bytes, uint32_t *ways,
                            uint32_t *line_bytes);
void machine_detach(machine_run *r);

#endif
