/* err.h - one error message carried back to the command that reports it.
 *
 * Loaders never print or exit; they fill an rc_err and return -1, so the
 * command decides the exit code (2 for bad input, 1 for a failure while
 * running) and nothing is written after a bad input. */
#ifndef RC_ERR_H
#define RC_ERR_H

/* Room for a message that names two whole paths of the longest length
 * rcsim takes (4095 characters), never cutting one. */
typedef struct {
    char msg[12288];
} rc_err;

/* Formats the message into err and returns -1, so callers can write
 * `return rc_fail(err, ...)`. */
int rc_fail(rc_err *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
