/*
 * ranges.h - the values a model parameter or command may take (ranges.c).
 *
 * Depends on pyctrl_model.h only, so that the plant FMUs compile the same
 * file and refuse the same values as pyctrl-sim (one source of truth).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_SIM_RANGES_H
#define PYCTRL_SIM_RANGES_H

#include <stddef.h>

#include "pyctrl_model.h"

/* The range of v (the model's row, else its unit's default); 0 if any
 * finite value goes. */
int sim_range_of(const pyctrl_model *m, const pyctrl_model_var *v, pyctrl_model_range *out);
int sim_range_contains(const pyctrl_model_range *r, double x);
/* "[0, 1]", "(0, inf)" */
void sim_range_text(const pyctrl_model_range *r, char *buf, size_t cap);

#endif
