/*
 * paths.c - file names that must outlive a controller's os.chdir().
 *
 * The output's temporary file is renamed, and the --final-state file
 * written, after the controller has run; a relative name would then be
 * taken from whatever directory the controller left the process in, and
 * the rows stay behind in a stray FILE.<pid>.tmp (issue 20, N4).  So such
 * names are made absolute before the controller starts.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
/* getcwd is POSIX, not C99. */
#define _POSIX_C_SOURCE 200809L

#include "sim_internal.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

int sim_absolute_path(const char *path, char *out, size_t cap)
{
    char cwd[SIM_PATH_CAP];
    int n;
    if (path[0] == '/') {
        n = snprintf(out, cap, "%s", path);
    } else {
        if (getcwd(cwd, sizeof cwd) == NULL) {
            return -1;
        }
        /* "/" itself needs no separator after it. */
        n = snprintf(out, cap, "%s%s%s", cwd, cwd[1] != '\0' ? "/" : "", path);
    }
    if (n < 0 || (size_t)n >= cap) {
        errno = ENAMETOOLONG;
        return -1;
    }
    return 0;
}
