#include "ufm/config.h"

#include <errno.h>
#include <limits.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* Tables are small (tens of keys); a fixed cap keeps the seen-flags on the stack. */
#define UFM_CFG_MAX_KEYS 256

typedef struct {
    const char *path;
    const ufm_cfg_key_t *keys;
    size_t n;
    unsigned char seen[UFM_CFG_MAX_KEYS];
    ufm_cfg_status_t st;
    char *err;
    size_t err_len;
    FILE *f;
    int line; /* Debian's inih passes no line numbers to the handler: our reader counts them */
} loader_t;

const char *ufm_cfg_strerror(ufm_cfg_status_t st)
{
    switch (st) {
    case UFM_CFG_OK: return "ok";
    case UFM_CFG_E_OPEN: return "cannot open configuration file";
    case UFM_CFG_E_SYNTAX: return "syntax error";
    case UFM_CFG_E_UNKNOWN: return "unknown key";
    case UFM_CFG_E_DUPLICATE: return "key given twice";
    case UFM_CFG_E_VALUE: return "bad value";
    case UFM_CFG_E_RANGE: return "value out of range";
    case UFM_CFG_E_MISSING: return "missing key";
    case UFM_CFG_E_TABLE: return "malformed key table";
    }
    return "unknown status";
}

static void fail(loader_t *ld, ufm_cfg_status_t st, const char *fmt, ...)
{
    if (ld->st != UFM_CFG_OK)
        return; /* keep the first error: later ones are often its consequences */
    ld->st = st;
    if (ld->err && ld->err_len) {
        int k = snprintf(ld->err, ld->err_len, "%s: ", ld->path);
        if (k < 0 || (size_t)k >= ld->err_len)
            return;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(ld->err + k, ld->err_len - (size_t)k, fmt, ap);
        va_end(ap);
    }
}

static int owns_section(const loader_t *ld, const char *section)
{
    for (size_t i = 0; i < ld->n; ++i)
        if (strcmp(ld->keys[i].section, section) == 0)
            return 1;
    return 0;
}

static int parse_bool(const char *v, int *out)
{
    static const char *const yes[] = {"1", "true", "yes", "on"};
    static const char *const no[] = {"0", "false", "no", "off"};
    for (size_t i = 0; i < sizeof yes / sizeof *yes; ++i) {
        if (strcasecmp(v, yes[i]) == 0) { *out = 1; return 1; }
        if (strcasecmp(v, no[i]) == 0) { *out = 0; return 1; }
    }
    return 0;
}

static void store(loader_t *ld, const ufm_cfg_key_t *k, const char *v, int line)
{
    const char *where = k->section;
    switch (k->type) {
    case UFM_CFG_DOUBLE:
    case UFM_CFG_INT: {
        char *end = NULL;
        errno = 0;
        double x = strtod(v, &end);
        if (end == v || *end != '\0' || errno == ERANGE || !isfinite(x)) {
            fail(ld, UFM_CFG_E_VALUE, "line %d: [%s] %s = '%s' is not a finite number", line, where,
                 k->key, v);
            return;
        }
        if (k->type == UFM_CFG_INT && x != floor(x)) {
            fail(ld, UFM_CFG_E_VALUE, "line %d: [%s] %s = '%s' is not an integer", line, where,
                 k->key, v);
            return;
        }
        if (!(x >= k->min && x <= k->max)) {
            fail(ld, UFM_CFG_E_RANGE, "line %d: [%s] %s = %s is outside [%g, %g]", line, where,
                 k->key, v, k->min, k->max);
            return;
        }
        if (k->type == UFM_CFG_DOUBLE)
            *(double *)k->dst = x;
        else
            *(int *)k->dst = (int)x;
        return;
    }
    case UFM_CFG_BOOL:
        if (!parse_bool(v, (int *)k->dst))
            fail(ld, UFM_CFG_E_VALUE, "line %d: [%s] %s = '%s' is not a boolean (0/1)", line, where,
                 k->key, v);
        return;
    case UFM_CFG_STRING:
        if (strlen(v) >= UFM_CFG_STRLEN) {
            fail(ld, UFM_CFG_E_VALUE, "line %d: [%s] %s is longer than %d characters", line, where,
                 k->key, UFM_CFG_STRLEN - 1);
            return;
        }
        memcpy(k->dst, v, strlen(v) + 1);
        return;
    }
    fail(ld, UFM_CFG_E_TABLE, "[%s] %s has an unknown type", where, k->key);
}

static char *read_line(char *str, int num, void *stream)
{
    loader_t *ld = stream;
    char *r = fgets(str, num, ld->f);
    if (r)
        ++ld->line;
    return r;
}

static int on_pair(void *user, const char *section, const char *name, const char *value)
{
    loader_t *ld = user;
    int line = ld->line;
    if (!owns_section(ld, section))
        return 1;
    for (size_t i = 0; i < ld->n; ++i) {
        const ufm_cfg_key_t *k = &ld->keys[i];
        if (strcmp(k->section, section) != 0 || strcmp(k->key, name) != 0)
            continue;
        if (ld->seen[i]) {
            fail(ld, UFM_CFG_E_DUPLICATE, "line %d: [%s] %s is given twice", line, section, name);
            return 1;
        }
        ld->seen[i] = 1;
        store(ld, k, value, line);
        return 1;
    }
    fail(ld, UFM_CFG_E_UNKNOWN, "line %d: [%s] has no key '%s'", line, section, name);
    return 1; /* keep going: only the first error is reported, but inih must not stop on us */
}

static ufm_cfg_status_t load(const char *path, const ufm_cfg_key_t *keys, size_t n_keys, int optional,
                             unsigned char *present, char *err, size_t err_len)
{
    loader_t ld = {.path = path, .keys = keys, .n = n_keys, .st = UFM_CFG_OK, .err = err,
                   .err_len = err_len};
    if (err && err_len)
        err[0] = '\0';
    if (n_keys > UFM_CFG_MAX_KEYS || (n_keys && !keys)) {
        fail(&ld, UFM_CFG_E_TABLE, "key table of %zu entries (at most %d)", n_keys, UFM_CFG_MAX_KEYS);
        return ld.st;
    }
    for (size_t i = 0; i < n_keys; ++i) {
        if (!keys[i].section || !keys[i].key || !keys[i].dst) {
            fail(&ld, UFM_CFG_E_TABLE, "key table entry %zu is incomplete", i);
            return ld.st;
        }
        /* An INT key's bounds must fit an int, or a value in range could overflow the cast. */
        if (keys[i].type == UFM_CFG_INT && !(keys[i].min >= INT_MIN && keys[i].max <= INT_MAX)) {
            fail(&ld, UFM_CFG_E_TABLE, "[%s] %s: integer bounds beyond int", keys[i].section, keys[i].key);
            return ld.st;
        }
    }
    FILE *f = fopen(path, "r");
    if (!f) {
        fail(&ld, UFM_CFG_E_OPEN, "cannot open: %s", strerror(errno));
        return ld.st;
    }
    ld.f = f;
    int r = ini_parse_stream(read_line, &ld, on_pair, &ld);
    fclose(f);
    if (r > 0)
        fail(&ld, UFM_CFG_E_SYNTAX, "line %d: not 'key = value', '[section]' or a comment", r);
    else if (r < 0)
        fail(&ld, UFM_CFG_E_OPEN, "read error");
    for (size_t i = 0; i < n_keys && ld.st == UFM_CFG_OK && !optional; ++i)
        if (!ld.seen[i])
            fail(&ld, UFM_CFG_E_MISSING, "[%s] %s is missing", keys[i].section, keys[i].key);
    if (present)
        for (size_t i = 0; i < n_keys; ++i)
            present[i] = ld.seen[i];
    return ld.st;
}

ufm_cfg_status_t ufm_cfg_load(const char *path, const ufm_cfg_key_t *keys, size_t n_keys, char *err,
                              size_t err_len)
{
    return load(path, keys, n_keys, 0, NULL, err, err_len);
}

ufm_cfg_status_t ufm_cfg_load_optional(const char *path, const ufm_cfg_key_t *keys, size_t n_keys,
                                       unsigned char *present, char *err, size_t err_len)
{
    return load(path, keys, n_keys, 1, present, err, err_len);
}
