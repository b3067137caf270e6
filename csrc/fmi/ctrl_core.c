/*
 * ctrl_core.c - the part of a controller FMU that is not FMI: libpyctrl
 * found and opened at run time, the controller created at the end of
 * initialisation, exchange() at the sample instants of each step, and the
 * FMU state.  See ctrl_core.h.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE /* RTLD_NOLOAD */

#include "ctrl_config.h"
#include "ctrl_core.h"

#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- libpyctrl, opened once per FMU binary ------------------------------- */

static struct {
    pyctrl_new_fn *new_;
    pyctrl_exchange_fn *exchange;
    pyctrl_last_error_fn *last_error;
    pyctrl_free_fn *free_;
    pyctrl_get_state_fn *get_state;
    pyctrl_set_state_fn *set_state;
    pyctrl_state_free_fn *state_free;
} api;
static int api_ok = 0;
static pthread_mutex_t api_lock = PTHREAD_MUTEX_INITIALIZER;

/* ISO C has no cast from an object pointer to a function pointer: copy the bits. */
static int bind(void *lib, const char *name, void *slot)
{
    void *sym = dlsym(lib, name);
    if (!sym)
        return -1;
    memcpy(slot, &sym, sizeof sym);
    return 0;
}

static void *try_open(const char *path, int flags, char *tried, size_t cap)
{
    void *lib = dlopen(path, flags);
    if (!lib && tried) {
        size_t used = strlen(tried);
        const char *why = dlerror();
        snprintf(tried + used, cap - used, "%s%s (%s)", used ? "; " : "", path, why ? why : "not found");
    }
    return lib;
}

/* Order: a libpyctrl already in the process (a Python host that imported
 * pyctrl), $PYCTRL_LIB_DIR, the one of the installation that exported the
 * FMU, then the loader's search path (LD_LIBRARY_PATH). */
static void *open_libpyctrl(char *tried, size_t cap)
{
    const int flags = RTLD_NOW | RTLD_GLOBAL;
    const char *dirs = getenv("PYCTRL_LIB_DIR");
    char path[4096];
    void *lib = dlopen("libpyctrl.so", flags | RTLD_NOLOAD);
    if (lib)
        return lib;
    while (dirs && *dirs) {
        size_t len = strcspn(dirs, ":");
        if (len > 0) {
            snprintf(path, sizeof path, "%.*s/libpyctrl.so", (int)len, dirs);
            if ((lib = try_open(path, flags, tried, cap)) != NULL)
                return lib;
        }
        dirs += len + (dirs[len] == ':');
    }
    if (CTRL_LIBPYCTRL[0] && (lib = try_open(CTRL_LIBPYCTRL, flags, tried, cap)) != NULL)
        return lib;
    return try_open("libpyctrl.so", flags, tried, cap);
}

static int load_api(ctrl_core *core)
{
    char tried[6144] = "", msg[8192];
    void *lib;
    pthread_mutex_lock(&api_lock);
    if (api_ok) {
        pthread_mutex_unlock(&api_lock);
        return 0;
    }
    lib = open_libpyctrl(tried, sizeof tried);
    if (!lib) {
        pthread_mutex_unlock(&api_lock);
        snprintf(msg, sizeof msg,
                 "pyctrl FMU: libpyctrl not found; tried %s. Install pyctrl (pip install pyctrl) where this "
                 "FMU runs and set PYCTRL_LIB_DIR to the folder holding libpyctrl.so "
                 "(python -c \"import pyctrl._paths as p; print(p.libpyctrl_path().parent)\")",
                 tried);
        core->log(core->log_env, 1, msg);
        return -1;
    }
    if (bind(lib, "pyctrl_new", &api.new_) || bind(lib, "pyctrl_exchange", &api.exchange) ||
        bind(lib, "pyctrl_last_error", &api.last_error) || bind(lib, "pyctrl_free", &api.free_) ||
        bind(lib, "pyctrl_get_state", &api.get_state) || bind(lib, "pyctrl_set_state", &api.set_state) ||
        bind(lib, "pyctrl_state_free", &api.state_free)) {
        /* Not dlclose'd: it may hold a live interpreter. */
        pthread_mutex_unlock(&api_lock);
        core->log(core->log_env, 1,
                  "pyctrl FMU: the libpyctrl found lacks pyctrl_get_state and the other calls this FMU needs; "
                  "it is older than the pyctrl that exported the FMU: upgrade pyctrl or set PYCTRL_LIB_DIR");
        return -1;
    }
    api_ok = 1;
    pthread_mutex_unlock(&api_lock);
    return 0;
}

/* ---- instances ----------------------------------------------------------- */

static char *dup_text(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

static int hex(int c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

/* A folder path from FMI 2's resource URI ("file:///a%20b/", "file:/a/",
 * "file://localhost/a/") or FMI 3's plain path. */
static char *resource_folder(const char *where)
{
    char *out, *o;
    const char *p = where;
    if (!where || !*where)
        return NULL;
    if (strncmp(p, "file:", 5) == 0) {
        p += 5;
        if (strncmp(p, "//localhost/", 12) == 0)
            p += 11;
        else if (strncmp(p, "///", 3) == 0)
            p += 2;
    }
    out = o = malloc(strlen(p) + 1);
    if (!out)
        return NULL;
    while (*p) {
        if (p[0] == '%' && hex(p[1]) >= 0 && hex(p[2]) >= 0) {
            *o++ = (char)(hex(p[1]) * 16 + hex(p[2]));
            p += 3;
        } else {
            *o++ = *p++;
        }
    }
    while (o > out + 1 && o[-1] == '/')
        o--;
    *o = '\0';
    return out;
}

int ctrl_core_init(ctrl_core *core, const char *resources, ctrl_log_fn *log, void *log_env)
{
    memset(core, 0, sizeof *core);
    core->log = log;
    core->log_env = log_env;
    if (load_api(core) != 0)
        return -1;
    core->target = dup_text(CTRL_TARGET);
    core->settings = dup_text(CTRL_SETTINGS);
    core->resources = resource_folder(resources);
    if (!core->target || !core->settings) {
        log(log_env, 1, "pyctrl FMU: out of memory");
        ctrl_core_release(core);
        return -1;
    }
    return 0;
}

void ctrl_core_reset(ctrl_core *core)
{
    if (core->c) {
        api.free_(core->c);
        core->c = NULL;
    }
    core->started = 0;
    core->next_k = 0;
    memset(core->u, 0, sizeof core->u);
    memset(core->y, 0, sizeof core->y);
}

int ctrl_core_defaults(ctrl_core *core)
{
    char *target = dup_text(CTRL_TARGET), *settings = dup_text(CTRL_SETTINGS);
    if (!target || !settings) {
        free(target);
        free(settings);
        core->log(core->log_env, 1, "pyctrl FMU: out of memory");
        return -1;
    }
    free(core->target);
    free(core->settings);
    core->target = target;
    core->settings = settings;
    return 0;
}

void ctrl_core_release(ctrl_core *core)
{
    ctrl_core_reset(core);
    free(core->target);
    free(core->settings);
    free(core->resources);
    core->target = core->settings = core->resources = NULL;
}

int ctrl_core_set_string(ctrl_core *core, unsigned vr, const char *value)
{
    char **slot = vr == CTRL_VR_TARGET ? &core->target : vr == CTRL_VR_SETTINGS ? &core->settings : NULL;
    char msg[256], *copy;
    if (!slot) {
        snprintf(msg, sizeof msg, "pyctrl FMU: value reference %u is not a string parameter (%d is the target, "
                 "%d the settings)", vr, CTRL_VR_TARGET, CTRL_VR_SETTINGS);
        core->log(core->log_env, 1, msg);
        return -1;
    }
    if (core->started) {
        core->log(core->log_env, 1, "pyctrl FMU: the target and the settings can only be set before the end of "
                                    "initialisation (the controller exists now)");
        return -1;
    }
    if (!value || !(copy = dup_text(value))) {
        core->log(core->log_env, 1, value ? "pyctrl FMU: out of memory" : "pyctrl FMU: a string value is NULL");
        return -1;
    }
    free(*slot);
    *slot = copy;
    return 0;
}

const char *ctrl_core_get_string(const ctrl_core *core, unsigned vr)
{
    return vr == CTRL_VR_TARGET ? core->target : vr == CTRL_VR_SETTINGS ? core->settings : NULL;
}

/* A carried module is imported from resources/python: put it on sys.path
 * through libpyctrl itself (a throw-away controller whose constructor does
 * it), so that this binary needs no Python headers or symbols. */
static int add_carried_path(ctrl_core *core)
{
    char *settings, *o, msg[8192];
    const char *p;
    pyctrl_controller *c;
    if (!CTRL_CARRIES_MODULE)
        return 0;
    if (!core->resources) {
        core->log(core->log_env, 1, "pyctrl FMU: the host gave no resource location, and this FMU's controller "
                                    "module is in its resources folder");
        return -1;
    }
    settings = o = malloc(2 * strlen(core->resources) + 32);
    if (!settings) {
        core->log(core->log_env, 1, "pyctrl FMU: out of memory");
        return -1;
    }
    o += sprintf(o, "{\"folder\": \"");
    for (p = core->resources; *p; p++) {
        if (*p == '"' || *p == '\\')
            *o++ = '\\';
        *o++ = *p;
    }
    strcpy(o, "/python\"}");
    c = api.new_("pyctrl.fmu._runtime:SysPath", settings, 0, 0);
    free(settings);
    if (!c) {
        snprintf(msg, sizeof msg, "pyctrl FMU: cannot put the carried module on sys.path: %s", api.last_error());
        core->log(core->log_env, 1, msg);
        return -1;
    }
    api.free_(c);
    return 0;
}

int ctrl_core_start(ctrl_core *core, double t_start)
{
    char msg[16384];
    if (core->started)
        return 0;
    if (add_carried_path(core) != 0)
        return -1;
    core->c = api.new_(core->target, core->settings, CTRL_NU, CTRL_NY);
    if (!core->c) {
        snprintf(msg, sizeof msg, "%s", api.last_error());
        core->log(core->log_env, 1, msg);
        return -1;
    }
    core->t_start = t_start;
    core->now = t_start;
    core->next_k = 0;
    core->started = 1;
    return 0;
}

static int exchange_at(ctrl_core *core, double t)
{
    char msg[16384];
    if (api.exchange(core->c, t, core->u, CTRL_NU, core->y, CTRL_NY) == 0)
        return 0;
    /* pyctrl's message names the target and the time and holds the traceback. */
    snprintf(msg, sizeof msg, "%s", api.last_error());
    core->log(core->log_env, 1, msg);
    return -1;
}

int ctrl_core_step(ctrl_core *core, double t, double h)
{
    const double period = CTRL_SAMPLE_PERIOD;
    double end = t + h, eps;
    char msg[256];
    if (!core->started) {
        core->log(core->log_env, 1, "pyctrl FMU: doStep before the end of initialisation");
        return -1;
    }
    if (!(h >= 0) || !isfinite(t) || !isfinite(h)) {
        snprintf(msg, sizeof msg, "pyctrl FMU: doStep at t=%.10g s with step size %.10g: need a finite t and h >= 0",
                 t, h);
        core->log(core->log_env, 1, msg);
        return -1;
    }
    if (period <= 0) {
        if (exchange_at(core, t) != 0)
            return -1;
        core->now = end;
        return 0;
    }
    /* Instants t_start + k*period from an integer k: no drift over a long run. */
    eps = 1e-9 * fmax(period, fabs(end));
    if (core->t_start + (double)core->next_k * period < t - eps) /* the master skipped ahead */
        core->next_k = (long long)ceil((t - eps - core->t_start) / period);
    while (core->t_start + (double)core->next_k * period < end - eps) {
        if (exchange_at(core, core->t_start + (double)core->next_k * period) != 0)
            return -1;
        core->next_k++;
    }
    core->now = end;
    return 0;
}

/* ---- FMU state ----------------------------------------------------------- */

int ctrl_core_get_state(ctrl_core *core, ctrl_state **out)
{
    char msg[16384];
    ctrl_state *s = calloc(1, sizeof *s);
    *out = NULL;
    if (!s) {
        core->log(core->log_env, 1, "pyctrl FMU: out of memory saving the state");
        return -1;
    }
    s->t_start = core->t_start;
    s->now = core->now;
    s->next_k = core->next_k;
    s->started = core->started;
    memcpy(s->u, core->u, sizeof s->u);
    memcpy(s->y, core->y, sizeof s->y);
    if (core->started) {
        if (api.get_state(core->c, &s->blob, &s->blob_size) != 0) {
            snprintf(msg, sizeof msg, "%s", api.last_error());
            core->log(core->log_env, 1, msg);
            free(s);
            return -1;
        }
        s->blob_from_lib = 1;
    }
    *out = s;
    return 0;
}

int ctrl_core_set_state(ctrl_core *core, const ctrl_state *s)
{
    char msg[16384];
    int made = 0;
    if (s->started && !core->started) {
        /* A running state into an instance that was not initialised (FMI allows
         * fmi2SetFMUstate right after instantiation; fmusim restores so): make
         * the controller from this instance's target and settings first. */
        if (ctrl_core_start(core, s->t_start) != 0)
            return -1;
        made = 1;
    }
    if (!s->started && core->started) {
        /* Back to before initialisation: the controller is made again later. */
        ctrl_core_reset(core);
    } else if (s->started && api.set_state(core->c, s->blob, s->blob_size) != 0) {
        snprintf(msg, sizeof msg, "%s", api.last_error());
        core->log(core->log_env, 1, msg);
        if (made)
            ctrl_core_reset(core); /* as it was: not initialised */
        return -1;
    }
    if (s->started)
        core->t_start = s->t_start;
    core->now = s->now;
    core->next_k = s->next_k;
    memcpy(core->u, s->u, sizeof core->u);
    memcpy(core->y, s->y, sizeof core->y);
    return 0;
}

void ctrl_state_free(ctrl_state *s)
{
    if (!s)
        return;
    if (s->blob_from_lib)
        api.state_free(s->blob);
    else
        free(s->blob);
    free(s);
}

/* Serialised: magic, GUID (a state belongs to one FMU), nu, ny,
 * now, next_k, started, u, y, blob size, blob; numbers in this machine's byte order. */
/* 02: t_start added after the GUID's counts. */
static const char magic[8] = {'P', 'Y', 'C', 'T', 'S', 'T', '0', '2'};

size_t ctrl_state_size(const ctrl_state *s)
{
    return sizeof magic + sizeof CTRL_GUID + 2 * sizeof(int32_t) + 2 * sizeof(double) + sizeof(int64_t) +
           sizeof(int32_t) +
           sizeof s->u + sizeof s->y + sizeof(uint64_t) + s->blob_size;
}

#define PUT(p, v) (memcpy((p), &(v), sizeof(v)), (p) += sizeof(v))
#define GET(p, v) (memcpy(&(v), (p), sizeof(v)), (p) += sizeof(v))

void ctrl_state_write(const ctrl_state *s, unsigned char *buf)
{
    int32_t nu = CTRL_NU, ny = CTRL_NY, started = s->started;
    int64_t k = s->next_k;
    uint64_t n = s->blob_size;
    memcpy(buf, magic, sizeof magic);
    buf += sizeof magic;
    memcpy(buf, CTRL_GUID, sizeof CTRL_GUID);
    buf += sizeof CTRL_GUID;
    PUT(buf, nu);
    PUT(buf, ny);
    PUT(buf, s->t_start);
    PUT(buf, s->now);
    PUT(buf, k);
    PUT(buf, started);
    memcpy(buf, s->u, sizeof s->u);
    buf += sizeof s->u;
    memcpy(buf, s->y, sizeof s->y);
    buf += sizeof s->y;
    PUT(buf, n);
    if (n)
        memcpy(buf, s->blob, (size_t)n);
}

int ctrl_state_read(ctrl_core *core, const unsigned char *buf, size_t size, ctrl_state **out)
{
    int32_t nu, ny, started;
    int64_t k;
    double t_start, now;
    uint64_t n;
    const size_t head = ctrl_state_size(&(ctrl_state){0});
    ctrl_state *s;
    *out = NULL;
    if (!buf || size < head || memcmp(buf, magic, sizeof magic) != 0 ||
        memcmp(buf + sizeof magic, CTRL_GUID, sizeof CTRL_GUID) != 0) {
        core->log(core->log_env, 1, "pyctrl FMU: the serialised state is not one this FMU wrote (wrong size, "
                                    "format or GUID)");
        return -1;
    }
    buf += sizeof magic + sizeof CTRL_GUID;
    if (!(s = calloc(1, sizeof *s))) {
        core->log(core->log_env, 1, "pyctrl FMU: out of memory reading a state");
        return -1;
    }
    GET(buf, nu);
    GET(buf, ny);
    GET(buf, t_start);
    GET(buf, now);
    GET(buf, k);
    GET(buf, started);
    memcpy(s->u, buf, sizeof s->u);
    buf += sizeof s->u;
    memcpy(s->y, buf, sizeof s->y);
    buf += sizeof s->y;
    GET(buf, n);
    /* Bytes after the state are allowed: some hosts (fmpy) pass the buffer
     * of a C string, one NUL longer than what was serialised. */
    if (nu != CTRL_NU || ny != CTRL_NY || n > size - head) {
        core->log(core->log_env, 1, "pyctrl FMU: the serialised state is damaged (its sizes do not add up)");
        free(s);
        return -1;
    }
    s->t_start = t_start;
    s->now = now;
    s->next_k = k;
    s->started = started;
    s->blob_size = (size_t)n;
    if (n) {
        if (!(s->blob = malloc((size_t)n))) {
            core->log(core->log_env, 1, "pyctrl FMU: out of memory reading a state");
            free(s);
            return -1;
        }
        memcpy(s->blob, buf, (size_t)n);
    }
    *out = s;
    return 0;
}
