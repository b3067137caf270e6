/*
 * handles.c - the set of live controller handles.
 *
 * A Modelica tool or a user's C code may call pyctrl_exchange on a handle
 * that was already freed (OpenModelica re-constructs external objects).
 * Dereferencing it would crash or, worse, run another controller; looking
 * the pointer up in this set first turns that into a clear error.  An open
 * addressing hash set with linear probing and backward-shift deletion: no
 * tombstones, so 10^4 create/free cycles leave it as small as it started.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "internal.h"

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>

static pthread_mutex_t set_lock = PTHREAD_MUTEX_INITIALIZER;
static const void **slots = NULL;
static size_t capacity = 0; /* a power of two, or 0 */
static size_t count = 0;

static size_t slot_of(const void *h, size_t cap)
{
    uintptr_t x = (uintptr_t)h;
    x ^= x >> 17;
    x *= (uintptr_t)0x9E3779B97F4A7C15ull;
    x ^= x >> 29;
    return (size_t)x & (cap - 1);
}

static void insert_unlocked(const void **table, size_t cap, const void *h)
{
    size_t i = slot_of(h, cap);
    while (table[i])
        i = (i + 1) & (cap - 1);
    table[i] = h;
}

static int grow_unlocked(void)
{
    size_t new_cap = capacity ? capacity * 2 : 64;
    const void **table = calloc(new_cap, sizeof *table);
    size_t i;
    if (!table)
        return -1;
    for (i = 0; i < capacity; i++)
        if (slots[i])
            insert_unlocked(table, new_cap, slots[i]);
    free((void *)slots);
    slots = table;
    capacity = new_cap;
    return 0;
}

static long find_unlocked(const void *h)
{
    size_t i;
    if (!capacity || !h)
        return -1;
    for (i = slot_of(h, capacity); slots[i]; i = (i + 1) & (capacity - 1))
        if (slots[i] == h)
            return (long)i;
    return -1;
}

int pyctrl_handles_add(const void *h)
{
    int rc = 0;
    pthread_mutex_lock(&set_lock);
    /* Keep the load under one half so probes stay short. */
    if (2 * (count + 1) > capacity && grow_unlocked() != 0)
        rc = -1;
    else {
        insert_unlocked(slots, capacity, h);
        count++;
    }
    pthread_mutex_unlock(&set_lock);
    return rc;
}

int pyctrl_handles_contains(const void *h)
{
    long i;
    pthread_mutex_lock(&set_lock);
    i = find_unlocked(h);
    pthread_mutex_unlock(&set_lock);
    return i >= 0;
}

int pyctrl_handles_remove(const void *h)
{
    long found;
    size_t hole, j;
    pthread_mutex_lock(&set_lock);
    found = find_unlocked(h);
    if (found < 0) {
        pthread_mutex_unlock(&set_lock);
        return 0;
    }
    /* Backward-shift: move later members of the probe run into the hole
     * unless that would put them before their home slot. */
    hole = (size_t)found;
    slots[hole] = NULL;
    for (j = (hole + 1) & (capacity - 1); slots[j]; j = (j + 1) & (capacity - 1)) {
        size_t home = slot_of(slots[j], capacity);
        int movable = (j > hole) ? (home <= hole || home > j) : (home <= hole && home > j);
        if (movable) {
            slots[hole] = slots[j];
            slots[j] = NULL;
            hole = j;
        }
    }
    count--;
    pthread_mutex_unlock(&set_lock);
    return 1;
}

int pyctrl_handles_count(void)
{
    int n;
    pthread_mutex_lock(&set_lock);
    n = (int)count;
    pthread_mutex_unlock(&set_lock);
    return n;
}
