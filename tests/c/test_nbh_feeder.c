/*
 * test_nbh_feeder.c - C checks of the neighbourhood feeder: the branch
 * table is the reference's tree (topological order, 824 m, farthest node
 * 33 at 480 m, the nine leaves), and the exported pyctrl_feeder_voltages()
 * gives 230 V without injections, a rising far end with export and a
 * clear error for a wrong node count.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "feeder.h"
#include "pyctrl_feeder.h"
#include "pyctrl_sim.h"

#include <stdio.h>
#include <string.h>

static int failures;

#define CHECK(cond, ...)                                     \
    do {                                                     \
        if (!(cond)) {                                       \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__); \
            fprintf(stderr, __VA_ARGS__);                    \
            fprintf(stderr, "\n");                           \
            failures++;                                      \
        }                                                    \
    } while (0)

static double distance(const feeder_branch *b, int node)
{
    double d = 0.0;
    while (node != 1) {
        int i;
        for (i = 0; i < FEEDER_N_BRANCHES && b[i].child != node; i++) {
        }
        d += b[i].length_m;
        node = b[i].parent;
    }
    return d;
}

int main(void)
{
    const feeder_branch *b = feeder_branches();
    static const int leaves[] = {5, 12, 13, 21, 25, 28, 30, 33, 34};
    int is_parent[FEEDER_N_NODES + 1];
    double p[PYCTRL_FEEDER_NODES], v[PYCTRL_FEEDER_NODES], total = 0.0, far = 0.0;
    char err[256];
    int i, n, far_node = 0, n_leaves = 0;

    CHECK(feeder_check_topology(err, sizeof err) == 0, "topology: %s", err);
    memset(is_parent, 0, sizeof is_parent);
    for (i = 0; i < FEEDER_N_BRANCHES; i++) {
        total += b[i].length_m;
        is_parent[b[i].parent] = 1;
    }
    CHECK(total == 824.0, "total length %g m, the reference says 824 m", total);
    for (n = 2; n <= FEEDER_N_NODES; n++) {
        double d = distance(b, n);
        if (d > far) {
            far = d;
            far_node = n;
        }
        if (!is_parent[n]) {
            CHECK(n_leaves < 9 && leaves[n_leaves] == n, "unexpected leaf %d", n);
            n_leaves++;
        }
    }
    CHECK(n_leaves == 9, "%d leaves, the reference lists 9", n_leaves);
    CHECK(far_node == 33 && far == 480.0, "farthest node %d at %g m, the reference says 33 at 480 m", far_node, far);

    memset(p, 0, sizeof p);
    CHECK(pyctrl_feeder_voltages(p, PYCTRL_FEEDER_NODES, v) == 0, "zero injection: %s", pyctrl_sim_last_error());
    for (n = 0; n < PYCTRL_FEEDER_NODES; n++) {
        CHECK(v[n] == 230.0, "zero injection: node %d at %.17g V", n + 1, v[n]);
    }
    for (n = 1; n < PYCTRL_FEEDER_NODES; n++) {
        p[n] = 2000.0;
    }
    CHECK(pyctrl_feeder_voltages(p, PYCTRL_FEEDER_NODES, v) == 0, "export: %s", pyctrl_sim_last_error());
    CHECK(v[32] > v[21] && v[21] > v[1] && v[1] > 230.0, "export: V33 %g, V22 %g, V2 %g", v[32], v[21], v[1]);

    CHECK(pyctrl_feeder_voltages(p, 33, v) != 0 && strstr(pyctrl_sim_last_error(), "34 nodes") != NULL,
          "wrong n_nodes not refused: %s", pyctrl_sim_last_error());

    if (failures == 0) {
        printf("test_nbh_feeder: all checks passed\n");
    }
    return failures == 0 ? 0 : 1;
}
