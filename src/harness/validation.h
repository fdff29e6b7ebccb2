/* validation.h - the validation table: every case of the validate
 * experiment measured natively (several repetitions) against its
 * simulated prediction on the calibrated host machine, per component.
 *
 * A case is one run of the experiment. The calibration cases are its
 * first run and the same run on each other scene, with other tiles and
 * from another point of the camera path (tiles of two sizes tell a
 * component's per-call cost from its per-event one, a span of motion its
 * holes from its covered pixels):
 * `rcsim calibrate` fits the cost table to them. Its native repetitions and its
 * simulated run are found by config hash (record.h), so the table holds
 * exactly the runs of the machine file as it is now: a new calibration is
 * a new machine file, and its runs are new runs. */
#ifndef RC_VALIDATION_H
#define RC_VALIDATION_H

#include <sqlite3.h>
#include <stdio.h>

#include "run.h"

/* The hand-off between the host's cores in round `round` of validate
 * (calibrate_handoff), measured now unless the table validation_rounds
 * has it already. 0, or -1 with err. */
int val_round_handoff(sqlite3 *db, int round, rc_err *err);
/* Their medians over rounds 1..repeats (0 without any); returns how many
 * rounds there were. */
int val_handoff_medians(sqlite3 *db, int repeats, double *line_ns, double *bulk_line_ns);

/* 1 when rc is a calibration case of the experiment whose first run is
 * first: the first run itself, or the same run on another scene, with
 * another tile size or from another path_start. */
int val_is_calibration(const run_config *first, const run_config *rc);

/* Replaces the validation table with the rows of cases[0..n) (calibration
 * cases as val_is_calibration says, the rest predictions), each measured over
 * repetitions 1..repeats. host_cores says which cases left the display a
 * core of its own. Prints the per-case errors and the per-component
 * summary to out; *ncalibration counts the calibration cases. Returns 0,
 * 1 when a case's runs are missing (the rest is written), -1 on error
 * (nothing written). */
int val_table_write(sqlite3 *db, const run_config *cases, int n, int repeats, int host_cores,
                    FILE *out, int *ncalibration, rc_err *err);

/* The cost table fitted to the calibration cases' native runs in db: per
 * component, the median time per event over repetitions 1..repeats,
 * measured in the same rounds as the predictions' (so that a drift of
 * the host's speed between a fit and the runs it predicts does not pass
 * for a model's error). It starts from the costs of the machine the cases
 * name, simulates the calibration cases on out_path (scenes[i] is
 * cases[i]'s scene; only the calibration cases' are used), fits
 * (calibrate_fit) and rewrites out_path: the machine file with its
 * [costs] replaced, and, where line_ns and bulk_line_ns are measured
 * (> 0), its hand-off between cores (intervention_line_ns, and
 * intervention_ns from bulk_line_ns) set from the same rounds: the
 * hypervisor moves that figure 3x to 4x in an hour, and calibrate's is
 * from another time. Prints each pass's rates to out. 0, or -1 with err. */
int val_fit_machine(sqlite3 *db, const run_config *cases, int n, int repeats, scene *scenes,
                    double line_ns, double bulk_line_ns, const char *out_path, FILE *out,
                    rc_err *err);

#endif
