/* hostile.h - what the hostile-input tests share: the repository's
 * scene and machine files, a config of the small base run, files
 * with one line changed, and a run that must be refused (exit 2, the
 * message, no database). Include after cmocka.h and helpers.h, once per
 * test program (its helpers are static). */
#ifndef RC_TEST_HOSTILE_H
#define RC_TEST_HOSTILE_H

#include <limits.h>
#include <sqlite3.h>
#include <sys/stat.h>

static char repo[PATH_MAX], teapot_ini[PATH_MAX], room_ini[PATH_MAX], machine_ini[PATH_MAX];
static char *machine_text, *teapot_text;

static int setup(void **state)
{
    (void)state;
    if (!getcwd(repo, sizeof repo) || !realpath("configs/scenes/teapot.ini", teapot_ini) ||
        !realpath("configs/scenes/room.ini", room_ini) ||
        !realpath("configs/machines/origin3800-32.ini", machine_ini))
        return -1;
    machine_text = read_all(machine_ini);
    teapot_text = read_all(teapot_ini);
    return machine_text && teapot_text ? 0 : -1;
}

/* Strings a test hands on without freeing them (paths passed straight to
 * run_refused), freed when the group ends so LeakSanitizer stays quiet. */
static char *kept_strings[256];
static size_t n_kept;

static inline char *kept(char *p)
{
    assert_true(n_kept < sizeof kept_strings / sizeof kept_strings[0]);
    kept_strings[n_kept++] = p;
    return p;
}

static int teardown(void **state)
{
    (void)state;
    while (n_kept)
        free(kept_strings[--n_kept]);
    free(machine_text);
    free(teapot_text);
    return 0;
}

/* text with the first `from` replaced by `to` (appended when absent),
 * written to the test folder as name; returns the path (its own copy). */
static char *variant(const char *name, const char *text, const char *from, const char *to)
{
    size_t n = strlen(text) + strlen(to) + 2;
    char *out = malloc(n);
    const char *at = from ? strstr(text, from) : NULL;
    if (from && !at)
        fail_msg("'%s' not found for %s", from, name);
    if (at)
        snprintf(out, n, "%.*s%s%s", (int)(at - text), text, to, at + strlen(from));
    else
        snprintf(out, n, "%s%s", text, to);
    char *path = strdup(write_text(name, out));
    free(out);
    return path;
}

/* The machine with one line changed. */
static char *machine_with(const char *name, const char *from, const char *to)
{
    return variant(name, machine_text, from, to);
}

/* The small base experiment of the issue: the teapot at 32x32, 2
 * renderers, tile 16, 0.2 s on origin3800-32; extra lines appended. */
static char *base_config(const char *name, const char *machine, const char *extra)
{
    char text[16384];
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 2\nwidth = 32\nheight = 32\n"
             "tile_size = 16\nmachine = %s\nduration = 0.2\n%s",
             teapot_ini, machine ? machine : machine_ini, extra ? extra : "");
    return strdup(write_text(name, text));
}

static char *tmp_path(const char *name)
{
    static char p[PATH_MAX];
    snprintf(p, sizeof p, "%s/%s", test_dir(), name);
    return p;
}

/* The folder part of path, in a static buffer. */
static inline const char *dirname_of(const char *path)
{
    static char d[PATH_MAX];
    snprintf(d, sizeof d, "%s", path);
    char *slash = strrchr(d, '/');
    if (slash)
        *slash = '\0';
    return d;
}

static int exists(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0;
}

static void expect(const rcsim_outcome *o, int code, const char *want1, const char *want2)
{
    if (o->code != code || (want1 && !strstr(o->err, want1)) || (want2 && !strstr(o->err, want2)))
        fail_msg("exit %d (wanted %d), stderr:\n%s\nwanted '%s' and '%s'", o->code, code, o->err,
                 want1 ? want1 : "", want2 ? want2 : "");
}

/* rcsim run CONFIG --db DB [--set ...]: bad input exits 2 and creates no
 * database. */
static void run_refused(const char *config, const char *set, const char *want1,
                        const char *want2)
{
    char *db = tmp_path("refused.db");
    unlink(db);
    const char *args[] = {"run", config, "--db", db, set ? "--set" : NULL, set, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 2, want1, want2);
    assert_false(exists(db));
}

static void sql(const char *db, const char *text)
{
    sqlite3 *h;
    assert_int_equal(sqlite3_open(db, &h), SQLITE_OK);
    char *msg = NULL;
    if (sqlite3_exec(h, text, NULL, NULL, &msg) != SQLITE_OK)
        fail_msg("%s: %s", text, msg);
    sqlite3_close(h);
}

/* rcsim with args (NULL-terminated, at most 8) run as the user nobody,
 * from root, its stdout and stderr into log (NULL: /dev/null); its wait
 * status, or -1 when nobody could not be had. */
static inline int rcsim_as_nobody(const char *const *args, const char *log)
{
    char exe[PATH_MAX];
    assert_non_null(realpath(rcsim_path(), exe));
    pid_t pid = fork();
    if (pid == 0) {
        if (setgid(65534) != 0 || setuid(65534) != 0)
            _exit(3);
        int fd = log ? open(log, O_WRONLY | O_CREAT | O_TRUNC, 0644) : open("/dev/null", O_WRONLY);
        dup2(fd, 1);
        dup2(fd, 2);
        const char *argv[10] = {"rcsim"};
        for (int i = 0; i < 8 && args[i]; i++)
            argv[i + 1] = args[i];
        execv(exe, (char *const *)argv);
        _exit(127);
    }
    int st;
    waitpid(pid, &st, 0);
    return WIFEXITED(st) && WEXITSTATUS(st) == 3 ? -1 : st;
}

#endif
