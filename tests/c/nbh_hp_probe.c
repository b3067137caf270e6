/*
 * nbh_hp_probe.c - the neighbourhood heat pump's map and operating point
 * (csrc/models/neighborhood/heatpump.c) as a filter, so that
 * tests/test_heatpump_map.py can check the C functions the plant calls,
 * point by point, without a simulation.
 *
 *   nbh_hp_probe [NAME=VALUE ...] < requests
 *
 * NAME=VALUE sets a parameter of the "neighborhood" model (defaults: its
 * variable table).  Each request line gives one answer line:
 *
 *   cop T_COND T_OUT                  -> COP
 *   op T_OUT FH T_SLAB T1 .. T10      -> t_cond_dhw q_dhw p_dhw cop_dhw t_cond_fh q_fh p_fh cop_fh
 *
 * (FH: the floor-heating demand 0..1, T1..T10 the tank layers from the top.)
 * A bad argument or line is one message on stderr naming it, exit 2.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "nbh.h"
#include "pyctrl_model.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_PARAMS 256

int main(int argc, char **argv)
{
    const pyctrl_model *m = pyctrl_model_find("neighborhood");
    double p[MAX_PARAMS];
    char line[1024];
    long lineno = 0;
    int i;

    if (m == NULL || m->n_params > MAX_PARAMS) {
        fprintf(stderr, "nbh_hp_probe: no neighborhood model with at most %d parameters in the registry\n",
                MAX_PARAMS);
        return 2;
    }
    pyctrl_model_defaults(m, p, NULL);
    for (i = 1; i < argc; i++) {
        char *eq = strchr(argv[i], '='), *end;
        double v;
        if (eq == NULL) {
            fprintf(stderr, "nbh_hp_probe: argument %d (%s) is not NAME=VALUE\n", i, argv[i]);
            return 2;
        }
        *eq = '\0';
        v = strtod(eq + 1, &end);
        if (end == eq + 1 || *end != '\0' || pyctrl_model_set_parameter(m, p, argv[i], v) != 0) {
            fprintf(stderr, "nbh_hp_probe: argument %d: no parameter %s or no number '%s'\n", i, argv[i], eq + 1);
            return 2;
        }
    }
    while (fgets(line, sizeof line, stdin) != NULL) {
        double v[3 + NBH_LAYERS];
        char word[8];
        int n;
        lineno++;
        n = sscanf(line, "%7s %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf", word, &v[0], &v[1], &v[2],
                   &v[3], &v[4], &v[5], &v[6], &v[7], &v[8], &v[9], &v[10], &v[11], &v[12]);
        if (n == 3 && strcmp(word, "cop") == 0) {
            printf("%.17g\n", nbh_cop(v[0], v[1]));
        } else if (n == 4 + NBH_LAYERS && strcmp(word, "op") == 0) {
            double xd[NBH_NXD];
            nbh_hp hp;
            memset(xd, 0, sizeof xd);
            xd[XD_T_SLAB] = v[2];
            for (i = 0; i < NBH_LAYERS; i++) {
                xd[XD_T_TANK + i] = v[3 + i];
            }
            nbh_hp_operating_point(p, xd, v[0], v[1], &hp);
            printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", hp.t_cond_dhw, hp.q_dhw, hp.p_dhw,
                   hp.cop_dhw, hp.t_cond_fh, hp.q_fh, hp.p_fh, hp.cop_fh);
        } else {
            fprintf(stderr, "nbh_hp_probe: line %ld is neither 'cop T_COND T_OUT' nor 'op T_OUT FH T_SLAB T1..T%d'\n",
                    lineno, NBH_LAYERS);
            return 2;
        }
    }
    return 0;
}
