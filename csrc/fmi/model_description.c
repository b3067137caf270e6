/*
 * model_description.c - prints the FMI 2.0 Co-Simulation modelDescription.xml
 * of a registered model from its variable table (the program
 * `pyctrl fmu export` compiles with the model sources and runs).  Written
 * in C, from the same table and fmu_rules.h as the FMU glue, so that value
 * references, causalities and tunability cannot drift from the binary.
 *
 *   pyctrl-fmu-describe MODEL VERSION START STOP STEP TOLERANCE [SOURCE ...]
 *
 * The guid attribute is printed as @GUID@: the caller derives the GUID from
 * this text and the sources (stable per model build) and substitutes it.
 * Exit status 0, or 2 with a message on stderr.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "fmu_rules.h"
#include "pyctrl_model.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* XML attribute text: the five predefined entities and no control characters. */
static void put_attr(const char *s)
{
    for (; s != NULL && *s != '\0'; s++) {
        switch (*s) {
        case '&': fputs("&amp;", stdout); break;
        case '<': fputs("&lt;", stdout); break;
        case '>': fputs("&gt;", stdout); break;
        case '"': fputs("&quot;", stdout); break;
        case '\'': fputs("&apos;", stdout); break;
        default:
            if ((unsigned char)*s < 0x20) {
                fputc(' ', stdout);
            } else {
                fputc(*s, stdout);
            }
        }
    }
}

/* Per table row: 1-based position in ModelVariables, 0 if not exposed
 * (fmu_variable_exposed, computed once: it is linear in the table). */
static int *exposure(const pyctrl_model *m)
{
    int *index = calloc((size_t)m->n_vars + 1, sizeof *index);
    int i, n = 0;
    if (index == NULL) {
        return NULL;
    }
    for (i = 0; i < m->n_vars; i++) {
        index[i] = fmu_variable_exposed(m, &m->vars[i]) ? ++n : 0;
    }
    return index;
}

static int listed_before(const pyctrl_model *m, const int *index, int upto, const char *unit)
{
    int i;
    for (i = 0; i < upto; i++) {
        if (index[i] && strcmp(m->vars[i].unit, unit) == 0) {
            return 1;
        }
    }
    return 0;
}

static int name_cmp(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* FMI needs unique names: sort the exposed ones and look at neighbours. */
static int check_names(const pyctrl_model *m, const int *index)
{
    const char **names = calloc((size_t)m->n_vars + (size_t)m->n_string_params + 1, sizeof *names);
    int i, n = 0, rc = 0;
    if (names == NULL) {
        fputs("pyctrl-fmu-describe: out of memory\n", stderr);
        return -1;
    }
    for (i = 0; i < m->n_vars; i++) {
        if (index[i]) {
            names[n++] = m->vars[i].name;
        }
    }
    for (i = 0; i < m->n_string_params; i++) {
        names[n++] = m->string_params[i];
    }
    qsort(names, (size_t)n, sizeof *names, name_cmp);
    for (i = 1; i < n; i++) {
        if (strcmp(names[i], names[i - 1]) == 0) {
            fprintf(stderr, "pyctrl-fmu-describe: model %s: variable name %s is used twice; FMI needs unique "
                    "names\n", m->name, names[i]);
            rc = -1;
            break;
        }
    }
    free(names);
    return rc;
}

int main(int argc, char **argv)
{
    const pyctrl_model *m;
    int *index;
    int i;

    if (argc < 7) {
        fputs("usage: pyctrl-fmu-describe MODEL VERSION START STOP STEP TOLERANCE [SOURCE ...]\n", stderr);
        return 2;
    }
    m = pyctrl_model_find(argv[1]);
    if (m == NULL) {
        fprintf(stderr, "pyctrl-fmu-describe: unknown model \"%s\" (known:", argv[1]);
        for (i = 0; i < pyctrl_model_count(); i++) {
            fprintf(stderr, " %s", pyctrl_model_at(i)->name);
        }
        fputs(")\n", stderr);
        return 2;
    }
    index = exposure(m);
    if (index == NULL || check_names(m, index) != 0) {
        free(index);
        return 2;
    }

    fputs("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", stdout);
    fputs("<fmiModelDescription fmiVersion=\"2.0\" modelName=\"", stdout);
    put_attr(m->name);
    fputs("\" guid=\"@GUID@\" description=\"", stdout);
    put_attr(m->description);
    fputs("\" generationTool=\"pyctrl ", stdout);
    put_attr(argv[2]);
    fputs("\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n", stdout);

    fputs("  <CoSimulation modelIdentifier=\"", stdout);
    put_attr(m->name);
    fputs("\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\"\n"
          "    canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\"\n"
          "    canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\"\n"
          "    canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"",
          stdout);
    if (argc > 7) {
        fputs(">\n    <SourceFiles>\n", stdout);
        for (i = 7; i < argc; i++) {
            fputs("      <File name=\"", stdout);
            put_attr(argv[i]);
            fputs("\"/>\n", stdout);
        }
        fputs("    </SourceFiles>\n  </CoSimulation>\n", stdout);
    } else {
        fputs("/>\n", stdout);
    }

    fputs("  <UnitDefinitions>\n", stdout);
    for (i = 0; i < m->n_vars; i++) {
        const pyctrl_model_var *v = &m->vars[i];
        if (v->unit[0] != '\0' && index[i] && !listed_before(m, index, i, v->unit)) {
            fputs("    <Unit name=\"", stdout);
            put_attr(v->unit);
            fputs("\"/>\n", stdout);
        }
    }
    fputs("  </UnitDefinitions>\n", stdout);

    fputs("  <LogCategories>\n"
          "    <Category name=\"logStatusError\" description=\"Errors (always logged)\"/>\n"
          "    <Category name=\"logEvents\" description=\"Instantiation and solver restarts\"/>\n"
          "  </LogCategories>\n", stdout);
    printf("  <DefaultExperiment startTime=\"%s\" stopTime=\"%s\" stepSize=\"%s\" tolerance=\"%s\"/>\n", argv[3],
           argv[4], argv[5], argv[6]);

    fputs("  <ModelVariables>\n", stdout);
    for (i = 0; i < m->n_vars; i++) {
        const pyctrl_model_var *v = &m->vars[i];
        const char *attrs = "";
        int with_start = 0;
        if (!index[i]) {
            continue;
        }
        switch (v->causality) {
        case PYCTRL_PARAMETER:
            attrs = fmu_parameter_tunable(m, v) ? "causality=\"parameter\" variability=\"tunable\""
                                                : "causality=\"parameter\" variability=\"fixed\"";
            with_start = 1;
            break;
        case PYCTRL_STATE:
            attrs = "causality=\"local\" variability=\"continuous\" initial=\"calculated\"";
            break;
        case PYCTRL_INPUT:
            attrs = "causality=\"input\" variability=\"continuous\"";
            with_start = 1;
            break;
        case PYCTRL_OUTPUT:
            attrs = "causality=\"output\" variability=\"continuous\" initial=\"calculated\"";
            break;
        }
        printf("    <!-- %d --><ScalarVariable name=\"", index[i]);
        put_attr(v->name);
        printf("\" valueReference=\"%d\" %s description=\"", i, attrs);
        put_attr(v->description);
        fputs("\">\n      <Real", stdout);
        if (with_start) {
            printf(" start=\"%.17g\"", v->start);
        }
        if (v->unit[0] != '\0') {
            fputs(" unit=\"", stdout);
            put_attr(v->unit);
            fputs("\"", stdout);
        }
        fputs("/>\n    </ScalarVariable>\n", stdout);
    }
    for (i = 0; i < m->n_string_params; i++) {
        printf("    <ScalarVariable name=\"");
        put_attr(m->string_params[i]);
        printf("\" valueReference=\"%d\" causality=\"parameter\" variability=\"fixed\" description=\"",
               m->n_vars + i);
        put_attr(m->string_param_descriptions != NULL ? m->string_param_descriptions[i] : "");
        fputs("\">\n      <String start=\"\"/>\n    </ScalarVariable>\n", stdout);
    }
    fputs("  </ModelVariables>\n", stdout);

    fputs("  <ModelStructure>\n    <Outputs>\n", stdout);
    for (i = 0; i < m->n_vars; i++) {
        if (m->vars[i].causality == PYCTRL_OUTPUT && index[i]) {
            printf("      <Unknown index=\"%d\"/>\n", index[i]);
        }
    }
    fputs("    </Outputs>\n    <InitialUnknowns>\n", stdout);
    for (i = 0; i < m->n_vars; i++) {
        if (m->vars[i].causality == PYCTRL_OUTPUT && index[i]) {
            printf("      <Unknown index=\"%d\"/>\n", index[i]);
        }
    }
    fputs("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n", stdout);
    free(index);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fputs("pyctrl-fmu-describe: write error on stdout\n", stderr);
        return 2;
    }
    return 0;
}
