/*
 * flatjson.c - a deliberately tiny JSON reader for native controller
 * settings: one object whose values are numbers or true/false.  Anything
 * else (strings, null, arrays, nested objects) is rejected with a message
 * naming the key, because native controllers have only numeric settings
 * and a silent misparse would change the control law.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "sim_internal.h"

#include <stdlib.h>
#include <string.h>

static const char *skip_ws(const char *s)
{
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') {
        s++;
    }
    return s;
}

/* What kind of value starts at s, for the error message. */
static const char *value_kind(const char *s)
{
    switch (*s) {
    case '"': return "a string";
    case '[': return "an array";
    case '{': return "an object";
    case 'n': return "null";
    case '\0': return "end of text";
    default: return "an invalid value";
    }
}

/* JSON number grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
 * Checked by hand because strtod also takes "inf", "0x1p3" and " 1". */
static const char *scan_number(const char *s)
{
    const char *p = s;
    if (*p == '-') {
        p++;
    }
    if (*p == '0') {
        p++;
    } else if (*p >= '1' && *p <= '9') {
        while (*p >= '0' && *p <= '9') {
            p++;
        }
    } else {
        return NULL;
    }
    if (*p == '.') {
        p++;
        if (!(*p >= '0' && *p <= '9')) {
            return NULL;
        }
        while (*p >= '0' && *p <= '9') {
            p++;
        }
    }
    if (*p == 'e' || *p == 'E') {
        p++;
        if (*p == '+' || *p == '-') {
            p++;
        }
        if (!(*p >= '0' && *p <= '9')) {
            return NULL;
        }
        while (*p >= '0' && *p <= '9') {
            p++;
        }
    }
    return p;
}

int sim_json_parse_flat(const char *who, const char *text, sim_json_member *out, int cap)
{
    const char *s;
    int n = 0;

    if (text == NULL) {
        return 0;
    }
    s = skip_ws(text);
    if (*s == '\0') {
        return 0;
    }
    if (*s != '{') {
        sim_set_error("%s: settings must be a JSON object like {\"low\": 20}, got: %s", who, text);
        return -1;
    }
    s = skip_ws(s + 1);
    if (*s == '}') {
        s = skip_ws(s + 1);
        goto check_end;
    }
    for (;;) {
        sim_json_member *m;
        const char *key_start;
        size_t key_len;

        if (*s != '"') {
            sim_set_error("%s: settings: expected a quoted key at offset %d of: %s", who, (int)(s - text), text);
            return -1;
        }
        key_start = s + 1;
        key_len = strcspn(key_start, "\"\\");
        if (key_start[key_len] != '"') {
            sim_set_error("%s: settings: unterminated or escaped key at offset %d of: %s", who,
                          (int)(s - text), text);
            return -1;
        }
        if (n >= cap) {
            sim_set_error("%s: settings: more than %d keys", who, cap);
            return -1;
        }
        m = &out[n];
        if (key_len >= sizeof m->key) {
            sim_set_error("%s: settings: key \"%.*s...\" is too long", who, 20, key_start);
            return -1;
        }
        memcpy(m->key, key_start, key_len);
        m->key[key_len] = '\0';
        s = skip_ws(key_start + key_len + 1);
        if (*s != ':') {
            sim_set_error("%s: settings key \"%s\": expected ':' after the key", who, m->key);
            return -1;
        }
        s = skip_ws(s + 1);
        if (strncmp(s, "true", 4) == 0) {
            m->value = 1.0;
            m->is_bool = 1;
            s += 4;
        } else if (strncmp(s, "false", 5) == 0) {
            m->value = 0.0;
            m->is_bool = 1;
            s += 5;
        } else {
            const char *end = scan_number(s);
            if (end == NULL) {
                sim_set_error("%s: settings key \"%s\": expected a number or true/false, got %s", who, m->key,
                              value_kind(s));
                return -1;
            }
            m->value = strtod(s, NULL);
            m->is_bool = 0;
            s = end;
        }
        n++;
        s = skip_ws(s);
        if (*s == ',') {
            s = skip_ws(s + 1);
            continue;
        }
        if (*s == '}') {
            s = skip_ws(s + 1);
            break;
        }
        sim_set_error("%s: settings key \"%s\": expected ',' or '}' after the value", who, m->key);
        return -1;
    }
check_end:
    if (*s != '\0') {
        sim_set_error("%s: settings: unexpected text after the object: %s", who, s);
        return -1;
    }
    return n;
}
