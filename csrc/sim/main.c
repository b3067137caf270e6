/*
 * main.c - the pyctrl-sim command line: parse arguments, install the
 * SIGINT/SIGTERM handlers, run pyctrl_sim_run() and map its result to the
 * exit status (0 ok, 1 run failed, 2 bad usage, 130 interrupted).
 *
 * Results go only to the --output file, never to stdout, so that Python
 * controllers printing to stdout cannot corrupt them.
 *
 * The run happens in a child process, watched by this one (supervise()):
 * a controller can end its process in ways no code in it sees
 * (os._exit(), a segfault, abort(), the OOM killer).  The two share a
 * pyctrl_sim_progress page, so the supervisor can say which controller
 * ended it, when and in which phase, finish the output file from the rows
 * on disk, and exit non-zero.  It passes signals on to the child once
 * each, and kills it if it has not stopped 5 s after the second (or at the
 * third).  If the supervisor itself is killed, the child gets SIGTERM,
 * a second one 5 s later and then SIGKILL (orphan.c).
 * PYCTRL_SIM_NO_SUPERVISOR=1 runs in one process.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
/* sigaction and clock_gettime are POSIX, not C99. */
#define _POSIX_C_SOURCE 200809L
/* strsignal */
#define _GNU_SOURCE

#include "pyctrl_sim.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define EXIT_RUN_FAILED 1
#define EXIT_USAGE 2
#define EXIT_INTERRUPTED 130

static const char usage[] =
    "usage: pyctrl-sim MODEL --controller TARGET [--settings JSON] --period S --stop-time S\n"
    "                  [--start-time S] [--rtol R] [--integrator NAME] [--param name=value ...]\n"
    "                  --output FILE [--stats]\n"
    "                  [--initial-state FILE] [--final-state FILE]\n"
    "       pyctrl-sim --list-models\n"
    "       pyctrl-sim MODEL --describe\n"
    "       pyctrl-sim --help\n"
    "\n"
    "Integrates MODEL (CVODE BDF, or per block: --integrator) and calls the controller every --period seconds\n"
    "from --start-time (default 0) while t <= --stop-time, as Modelica's\n"
    "when sample(startTime, samplePeriod) does.\n"
    "\n"
    "  --controller TARGET  native:hysteresis, or a Python target for pyctrl_new():\n"
    "                       \"package.module:Name\" or a registered name (\"hysteresis\"),\n"
    "                       or none (no exchange: inputs keep their start or --initial-state values)\n"
    "  --settings JSON      controller settings, a JSON object (default {})\n"
    "  --period S           sample period in seconds (> 0)\n"
    "  --start-time S       first sample and start of the integration (default 0)\n"
    "  --stop-time S        end of the integration\n"
    "  --rtol R             relative tolerance (default 1e-6; atol is 1e-8)\n"
    "  --integrator NAME    auto (default: blocks for a model with independent blocks of states,\n"
    "                       as neighborhood's dwellings, else cvode), cvode (CVODE BDF over all\n"
    "                       states) or blocks (each block on its own, explicit Dormand-Prince 5(4))\n"
    "  --param name=value   override a model parameter (repeatable)\n"
    "  --output FILE        result file: FILE.csv (flushed row by row) or FILE.mat\n"
    "                       (Dymola/OpenModelica MATLAB v4 trajectory)\n"
    "  --initial-state FILE start from a state file (time, states, inputs, parameters as\n"
    "                       \"name = value\" lines); its time is the start time\n"
    "  --final-state FILE   write the state at --stop-time to FILE (may be the --initial-state\n"
    "                       file); --output is then optional\n"
    "  --stats              print solver counters and run time to stderr\n"
    "  --describe           print MODEL's variables as JSON\n"
    "  --list-models        print the built-in model names\n"
    "\n"
    "Exit status: 0 success, 1 the run failed (controller or solver), 2 bad arguments,\n"
    "130 stopped by SIGINT/SIGTERM (the output file is complete up to the last sample).\n";

/* ---- the supervisor ---- */

static volatile pid_t child_pid;
static volatile sig_atomic_t supervisor_signals;

static void supervisor_on_signal(int sig)
{
    int saved_errno = errno;
    pid_t pid = child_pid;
    if (pid > 0) {
        if (sig == SIGALRM) {
            kill(pid, SIGKILL); /* it did not stop within 5 s of the second signal */
        } else {
            supervisor_signals = supervisor_signals + 1;
            if (supervisor_signals >= 3) {
                kill(pid, SIGKILL);
            } else {
                kill(pid, sig);
                if (supervisor_signals == 2) {
                    alarm(5);
                }
            }
        }
    }
    errno = saved_errno;
}

/* "during the exchange at t=3600 s", "while creating the controller (t=0 s)" */
static void phase_text(const pyctrl_sim_progress *pr, char *buf, size_t cap)
{
    const char *what;
    int at = 0;
    switch (pr->phase) {
    case PYCTRL_SIM_PHASE_SETUP: what = "while setting up the model"; break;
    case PYCTRL_SIM_PHASE_CREATE: what = "while creating the controller"; break;
    case PYCTRL_SIM_PHASE_INTEGRATE: what = "while integrating to"; at = 1; break;
    case PYCTRL_SIM_PHASE_EXCHANGE: what = "during the exchange at"; at = 1; break;
    case PYCTRL_SIM_PHASE_FINISH: what = "while writing the results and closing the controller"; break;
    case PYCTRL_SIM_PHASE_DONE: what = "after the run had finished"; break;
    default: what = "before the run started"; break;
    }
    snprintf(buf, cap, at ? "%s t=%.17g s" : "%s (t=%.17g s)", what, pr->time);
}

/* What is left of the output after the child died: finish it and say so. */
static void report_output(const char *output, pid_t pid, const pyctrl_sim_progress *pr)
{
    double t_last = NAN;
    long rows;
    if (output == NULL || output[0] == '\0') {
        return;
    }
    rows = pyctrl_sim_recover_output(output, (long)pid, &t_last);
    if (rows < 0) {
        /* Finished by the child itself (second signal), or never started. */
        if (pr->rows > 0) {
            fprintf(stderr, "pyctrl-sim: %s holds the %d rows up to t=%.17g s\n", output, pr->rows,
                    pr->last_row_time);
        }
        return;
    }
    if (rows > 0 && isfinite(t_last)) {
        fprintf(stderr, "pyctrl-sim: %s holds the %ld rows up to t=%.17g s\n", output, rows, t_last);
    } else {
        fprintf(stderr, "pyctrl-sim: %s holds no rows\n", output);
    }
}

/*
 * Fork the run.  Returns -1 in the child (which goes on to run), else the
 * exit status for the supervisor.  A failed fork runs unsupervised.
 */
static int supervise(const char *model, const char *controller, const char *output, pyctrl_sim_progress **shared)
{
    sigset_t block, old;
    struct sigaction sa;
    pyctrl_sim_progress *pr;
    pid_t parent = getpid(), pid;
    int status = 0, phase;
    char where[128];

    pr = mmap(NULL, sizeof *pr, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (pr == MAP_FAILED) {
        return -1;
    }
    memset(pr, 0, sizeof *pr);
    /* Held until each side has its handlers: none is lost in between. */
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    sigprocmask(SIG_BLOCK, &block, &old);
    pid = fork();
    if (pid < 0) {
        sigprocmask(SIG_SETMASK, &old, NULL);
        munmap(pr, sizeof *pr);
        return -1;
    }
    if (pid == 0) {
        /* The child dies with its supervisor: no orphan goes on writing
         * after a kill -9 of the process the user knows, even under a
         * controller that ignores SIGTERM (SIGTERM, the second after
         * PYCTRL_SIM_ORPHAN_GRACE_S, then SIGKILL: orphan.c). */
        if (pyctrl_sim_die_with_parent((long)parent, PYCTRL_SIM_ORPHAN_GRACE_S, 1) == 1) {
            _exit(EXIT_INTERRUPTED);
        }
        *shared = pr;
        pyctrl_sim_set_progress(pr);
        pyctrl_sim_catch_signals(PYCTRL_SIM_SIGNALS_HARD_STOP);
        sigprocmask(SIG_SETMASK, &old, NULL);
        return -1;
    }
    child_pid = pid;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = supervisor_on_signal;
    sigemptyset(&sa.sa_mask);
    /* A signal the caller ignores (a background job's SIGINT) stays
     * ignored, here as in the child. */
    {
        struct sigaction now;
        if (sigaction(SIGINT, NULL, &now) == 0 && now.sa_handler != SIG_IGN) {
            sigaction(SIGINT, &sa, NULL);
        }
        if (sigaction(SIGTERM, NULL, &now) == 0 && now.sa_handler != SIG_IGN) {
            sigaction(SIGTERM, &sa, NULL);
        }
    }
    sigaction(SIGALRM, &sa, NULL);
    sigprocmask(SIG_SETMASK, &old, NULL);
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            fprintf(stderr, "pyctrl-sim: waiting for the run failed: %s\n", strerror(errno));
            return EXIT_RUN_FAILED;
        }
    }
    alarm(0);
    child_pid = 0;
    phase = pr->phase;
    phase_text(pr, where, sizeof where);
    if (WIFEXITED(status) && phase == PYCTRL_SIM_PHASE_DONE) {
        return WEXITSTATUS(status); /* the run ended and said why itself */
    }
    if (supervisor_signals >= 2 || (supervisor_signals >= 1 && WIFEXITED(status) &&
                                    WEXITSTATUS(status) == EXIT_INTERRUPTED)) {
        fprintf(stderr, "pyctrl-sim: stopped hard on a second signal, %s\n", where);
        report_output(output, pid, pr);
        return EXIT_INTERRUPTED;
    }
    if (WIFSIGNALED(status)) {
        int sig = WTERMSIG(status);
        fprintf(stderr, "pyctrl-sim: the run of model %s under controller %s was killed by signal %d (%s) %s\n",
                model, controller, sig, strsignal(sig), where);
    } else {
        fprintf(stderr,
                "pyctrl-sim: controller %s ended the process (exit status %d, e.g. os._exit() or exit()) %s, "
                "before the run of model %s finished\n",
                controller, WEXITSTATUS(status), where, model);
    }
    report_output(output, pid, pr);
    return EXIT_RUN_FAILED;
}

static int usage_error(const char *fmt, const char *a, const char *b)
{
    fputs("pyctrl-sim: ", stderr);
    fprintf(stderr, fmt, a, b);
    fputs("\n(see pyctrl-sim --help)\n", stderr);
    return EXIT_USAGE;
}

static int parse_number(const char *option, const char *text, double *value)
{
    char *end;
    errno = 0;
    *value = strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE || !isfinite(*value)) {
        usage_error("%s expects a finite number, got \"%s\"", option, text);
        return -1;
    }
    return 0;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int list_models(void)
{
    int i;
    for (i = 0; i < pyctrl_sim_model_count(); i++) {
        printf("%s\n", pyctrl_sim_model_name(i));
    }
    return 0;
}

static int known_model(const char *name)
{
    int i;
    for (i = 0; i < pyctrl_sim_model_count(); i++) {
        if (strcmp(pyctrl_sim_model_name(i), name) == 0) {
            return 1;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    const char *model = NULL, *controller = NULL, *settings = NULL, *output = NULL;
    const char *initial_state = NULL, *final_state = NULL;
    double period = 0.0, start_time = 0.0, stop_time = 0.0, rtol = 1e-6;
    int have_period = 0, have_stop = 0, have_start = 0, describe = 0, stats = 0;
    char *params = NULL;
    size_t params_len = 0;
    pyctrl_sim_result *result = NULL;
    pyctrl_sim_progress *shared = NULL;
    const char *no_supervisor = getenv("PYCTRL_SIM_NO_SUPERVISOR");
    double t_begin;
    int status = EXIT_USAGE;
    int i, rc;

    for (i = 1; i < argc; i++) {
        const char *arg = argv[i];
        const char *value = NULL;
        char option[64];
        const char *eq;

        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            fputs(usage, stdout);
            status = 0;
            goto cleanup;
        }
        if (strcmp(arg, "--list-models") == 0) {
            status = list_models();
            goto cleanup;
        }
        if (strcmp(arg, "--describe") == 0) {
            describe = 1;
            continue;
        }
        if (strcmp(arg, "--stats") == 0) {
            stats = 1;
            continue;
        }
        if (strncmp(arg, "--", 2) != 0) {
            if (model != NULL) {
                status = usage_error("unexpected argument \"%s\" (the model is already \"%s\")", arg, model);
                goto cleanup;
            }
            model = arg;
            continue;
        }
        /* Options with a value: "--name value" or "--name=value". */
        eq = strchr(arg, '=');
        if (eq != NULL && (size_t)(eq - arg) < sizeof option) {
            memcpy(option, arg, (size_t)(eq - arg));
            option[eq - arg] = '\0';
            value = eq + 1;
        } else {
            snprintf(option, sizeof option, "%s", arg);
        }
        if (strcmp(option, "--controller") != 0 && strcmp(option, "--settings") != 0 &&
            strcmp(option, "--period") != 0 && strcmp(option, "--start-time") != 0 &&
            strcmp(option, "--stop-time") != 0 && strcmp(option, "--rtol") != 0 &&
            strcmp(option, "--integrator") != 0 &&
            strcmp(option, "--param") != 0 && strcmp(option, "--output") != 0 &&
            strcmp(option, "--initial-state") != 0 && strcmp(option, "--final-state") != 0) {
            status = usage_error("unknown option \"%s\"%s", arg, "");
            goto cleanup;
        }
        if (value == NULL) {
            if (i + 1 >= argc) {
                status = usage_error("%s needs a value%s", option, "");
                goto cleanup;
            }
            value = argv[++i];
        }
        if (strcmp(option, "--controller") == 0) {
            controller = value;
        } else if (strcmp(option, "--settings") == 0) {
            settings = value;
        } else if (strcmp(option, "--output") == 0) {
            output = value;
        } else if (strcmp(option, "--initial-state") == 0) {
            initial_state = value;
        } else if (strcmp(option, "--final-state") == 0) {
            final_state = value;
        } else if (strcmp(option, "--period") == 0) {
            if (parse_number(option, value, &period) != 0) {
                goto cleanup;
            }
            have_period = 1;
        } else if (strcmp(option, "--start-time") == 0) {
            if (parse_number(option, value, &start_time) != 0) {
                goto cleanup;
            }
            have_start = 1;
        } else if (strcmp(option, "--stop-time") == 0) {
            if (parse_number(option, value, &stop_time) != 0) {
                goto cleanup;
            }
            have_stop = 1;
        } else if (strcmp(option, "--integrator") == 0) {
            if (pyctrl_sim_set_integrator(value) != 0) {
                status = usage_error("--integrator must be auto, cvode or blocks, got \"%s\"%s", value, "");
                goto cleanup;
            }
        } else if (strcmp(option, "--rtol") == 0) {
            if (parse_number(option, value, &rtol) != 0) {
                goto cleanup;
            }
        } else { /* --param: joined as "a=1,b=2" for pyctrl_sim_run */
            size_t n = strlen(value);
            char *bigger;
            if (strchr(value, '=') == NULL || strchr(value, ',') != NULL) {
                status = usage_error("--param expects name=value, got \"%s\"%s", value, "");
                goto cleanup;
            }
            bigger = realloc(params, params_len + n + 2);
            if (bigger == NULL) {
                fputs("pyctrl-sim: out of memory\n", stderr);
                goto cleanup;
            }
            params = bigger;
            if (params_len > 0) {
                params[params_len++] = ',';
            }
            memcpy(params + params_len, value, n + 1);
            params_len += n;
        }
    }

    if (model == NULL) {
        status = usage_error("missing MODEL (one of --list-models)%s%s", "", "");
        goto cleanup;
    }
    if (!known_model(model)) {
        status = usage_error("unknown model \"%s\" (see pyctrl-sim --list-models)%s", model, "");
        goto cleanup;
    }
    if (describe) {
        const char *json = pyctrl_sim_describe(model);
        if (json == NULL) {
            fprintf(stderr, "%s\n", pyctrl_sim_last_error());
            status = EXIT_RUN_FAILED;
            goto cleanup;
        }
        printf("%s\n", json);
        status = 0;
        goto cleanup;
    }
    if (controller == NULL) {
        status = usage_error("missing --controller TARGET (e.g. native:hysteresis)%s%s", "", "");
        goto cleanup;
    }
    if (!have_period) {
        status = usage_error("missing --period S%s%s", "", "");
        goto cleanup;
    }
    if (!have_stop) {
        status = usage_error("missing --stop-time S%s%s", "", "");
        goto cleanup;
    }
    /* A chain of one-step runs needs only the state file, not a trajectory. */
    if ((output == NULL || output[0] == '\0') && final_state == NULL) {
        status = usage_error("missing --output FILE (.csv or .mat); results are never written to stdout%s%s", "",
                             "");
        goto cleanup;
    }

    if (no_supervisor == NULL || no_supervisor[0] == '\0' || strcmp(no_supervisor, "0") == 0) {
        status = supervise(model, controller, output, &shared);
        if (status >= 0) {
            goto cleanup;
        }
    }
    /* The first signal stops the run at the next sample with a complete
     * file (and interrupts a Python controller); a second one finishes
     * the file at once and exits 130 (signals.c). */
    if (shared == NULL) {
        pyctrl_sim_catch_signals(PYCTRL_SIM_SIGNALS_HARD_STOP);
    }

    t_begin = now_seconds();
    /* Without --start-time, a run from a state file starts at its time. */
    if (!have_start && initial_state != NULL) {
        start_time = NAN;
    }
    rc = pyctrl_sim_run_state(model, controller, settings, start_time, stop_time, period, rtol, params, output,
                              initial_state, final_state, &result);
    if (stats && result != NULL) {
        long steps = 0, nfe = 0, nex = 0, rejected = 0, events = 0;
        pyctrl_sim_result_stats(result, &steps, &nfe, &nex);
        pyctrl_sim_result_counter(result, "rejected_steps", &rejected);
        pyctrl_sim_result_counter(result, "events", &events);
        fprintf(stderr,
                "pyctrl-sim: %d rows, %ld exchanges, integrator %s: %ld steps (%ld rejected), %ld RHS evaluations, "
                "%ld events, %.6f s\n",
                pyctrl_sim_result_rows(result), nex, pyctrl_sim_result_integrator(result), steps, rejected, nfe,
                events, now_seconds() - t_begin);
    }
    switch (rc) {
    case PYCTRL_SIM_OK:
        status = 0;
        break;
    case PYCTRL_SIM_EINVAL:
        fprintf(stderr, "%s\n(see pyctrl-sim --help)\n", pyctrl_sim_last_error());
        status = EXIT_USAGE;
        break;
    case PYCTRL_SIM_ESTOPPED:
        fprintf(stderr, "%s\n", pyctrl_sim_last_error());
        status = EXIT_INTERRUPTED;
        break;
    default:
        fprintf(stderr, "%s\n", pyctrl_sim_last_error());
        status = EXIT_RUN_FAILED;
        break;
    }

cleanup:
    pyctrl_sim_result_free(result);
    free(params);
    return status;
}
