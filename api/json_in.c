/* Validation helpers: field tables, typed getters, JSON Pointer paths. Every problem is
 * recorded with the pointer of the offending value; validation goes on after a problem so
 * that one reply lists them all. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/internal.h"

void vc_fail(vctx *c, const char *path, const char *fmt, ...)
{
    char msg[512];
    char full[API_PATH_MAX * 2];
    va_list ap;

    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    snprintf(full, sizeof full, "%s%s", c->base != NULL ? c->base : "", path);
    api_problems_add(c->pr, full, "%s", msg);
}

int vc_failed(const vctx *c)
{
    return c->pr->count > 0 || c->pr->oom;
}

void vc_join(char *out, const char *path, const char *key)
{
    api_pointer_join(out, API_PATH_MAX, path, key);
}

void vc_index(char *out, const char *path, size_t i)
{
    api_pointer_index(out, API_PATH_MAX, path, i);
}

const char *vc_type_name(const json_t *v)
{
    if (api_fast_packed(v, NULL))
        return "an array";
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "an object";
    case JSON_ARRAY: return "an array";
    case JSON_STRING: return "a string";
    case JSON_INTEGER:
    case JSON_REAL: return "a number";
    case JSON_TRUE:
    case JSON_FALSE: return "a boolean";
    case JSON_NULL: return "null";
    }
    return "a value";
}

static void describe_types(unsigned types, char *out, size_t outsz)
{
    static const struct { unsigned bit; const char *name; } names[] = {
        {T_INT, "an integer"}, {T_NUM, "a number"}, {T_STR, "a string"},
        {T_BOOL, "a boolean"}, {T_ARR, "an array"}, {T_OBJ, "an object"},
    };
    size_t used = 0;
    int count = 0;

    out[0] = '\0';
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        if ((types & names[k].bit) == 0)
            continue;
        if (names[k].bit == T_NUM && (types & T_INT) != 0)
            continue;
        int w = snprintf(out + used, outsz - used, "%s%s", count > 0 ? " or " : "",
                         names[k].name);
        if (w < 0 || (size_t)w >= outsz - used)
            return;
        used += (size_t)w;
        count++;
    }
}

/* 0 when v has one of the types; else a message is written into why. */
static int type_ok(const json_t *v, unsigned types)
{
    if (json_is_number(v)) {
        double x = json_number_value(v);
        if ((types & T_INT) != 0)
            return isfinite(x) && x == floor(x);
        return (types & T_NUM) != 0 && isfinite(x);
    }
    if (api_fast_packed(v, NULL))
        return (types & T_ARR) != 0;
    if (json_is_string(v))
        return (types & T_STR) != 0;
    if (json_is_boolean(v))
        return (types & T_BOOL) != 0;
    if (json_is_array(v))
        return (types & T_ARR) != 0;
    if (json_is_object(v))
        return (types & T_OBJ) != 0;
    return 0;
}

int vc_check_object(vctx *c, json_t *obj, const char *path, const api_field *fields)
{
    const char *key;
    json_t *val;
    char sub[API_PATH_MAX];
    int bad = 0;

    if (!json_is_object(obj)) {
        vc_fail(c, path, "must be an object, not %s", vc_type_name(obj));
        return -1;
    }
    json_object_foreach(obj, key, val) {
        const api_field *f = NULL;
        for (const api_field *g = fields; g->name != NULL; g++) {
            if (strcmp(g->name, key) == 0) {
                f = g;
                break;
            }
        }
        if (f == NULL) {
            vc_join(sub, path, key);
            char allowed[400];
            size_t used = 0;
            allowed[0] = '\0';
            for (const api_field *g = fields; g->name != NULL; g++) {
                int w = snprintf(allowed + used, sizeof allowed - used, "%s%s",
                                 used > 0 ? ", " : "", g->name);
                if (w < 0 || (size_t)w >= sizeof allowed - used)
                    break;
                used += (size_t)w;
            }
            vc_fail(c, sub, "unknown field (allowed: %s)", allowed);
            bad = 1;
            continue;
        }
        if (!type_ok(val, f->types)) {
            char want[120];
            /* the path is built only for a message (a valid request needs none) */
            vc_join(sub, path, key);
            describe_types(f->types, want, sizeof want);
            if (json_is_number(val) && !isfinite(json_number_value(val)))
                vc_fail(c, sub, "must be finite");
            else if (json_is_number(val) && (f->types & T_INT) != 0)
                vc_fail(c, sub, "must be an integer, not %s", vc_type_name(val));
            else
                vc_fail(c, sub, "must be %s, not %s", want, vc_type_name(val));
            bad = 1;
        }
    }
    for (const api_field *g = fields; g->name != NULL; g++) {
        if (g->required && json_object_get(obj, g->name) == NULL) {
            vc_join(sub, path, g->name);
            vc_fail(c, sub, "required field is missing");
            bad = 1;
        }
    }
    return bad ? -1 : 0;
}

double vc_number(json_t *obj, const char *key, double def)
{
    json_t *v = json_object_get(obj, key);
    if (v != NULL && json_is_number(v))
        return json_number_value(v);
    if (v == NULL && isfinite(def))
        json_object_set_new(obj, key, json_real(def));
    return def;
}

const char *vc_string(json_t *obj, const char *key, const char *def)
{
    json_t *v = json_object_get(obj, key);
    if (v != NULL && json_is_string(v))
        return json_string_value(v);
    if (v == NULL && def != NULL)
        json_object_set_new(obj, key, json_string(def));
    return def;
}

/* The values read with vc_numbers: "signal" (requests.c), "t" and "w" (grid.c), "num" and
 * "den" (system.c), "u" as one array or one array per input (requests.c). Matrices, roots,
 * x0 and a compare's "submitted" result are read as jansson arrays. */
static const char *const packed_keys[] = {"signal", "t", "w", "num", "den", "u", NULL};
static const char *const packed_array_keys[] = {"u", NULL};
static const char *const unpacked_keys[] = {"submitted", NULL};
const api_fast_places api_request_packed_places = {
    .keys = packed_keys,
    .array_keys = packed_array_keys,
    .plain_keys = unpacked_keys,
};

int vc_numbers(vctx *c, json_t *v, const char *path, size_t min_len, size_t maxn,
               double **out, size_t *n)
{
    char sub[API_PATH_MAX];
    size_t len;
    double *x;

    *out = NULL;
    *n = 0;
    if (api_fast_packed(v, &len)) {
        /* every element is a finite number already (api/text/fastjson.h) */
        if (len < min_len) {
            vc_fail(c, path, "must have at least %zu element%s", min_len,
                    min_len == 1 ? "" : "s");
            return -1;
        }
        if (len > maxn) {
            vc_fail(c, path, "has %zu elements, more than the limit of %zu", len, maxn);
            return -1;
        }
        x = malloc((len > 0 ? len : 1) * sizeof *x);
        if (x == NULL) {
            c->pr->oom = 1;
            return -1;
        }
        api_fast_packed_copy(v, x);
        *out = x;
        *n = len;
        return 0;
    }
    if (!json_is_array(v)) {
        vc_fail(c, path, "must be an array of numbers, not %s", vc_type_name(v));
        return -1;
    }
    len = json_array_size(v);
    if (len < min_len) {
        vc_fail(c, path, "must have at least %zu element%s", min_len, min_len == 1 ? "" : "s");
        return -1;
    }
    if (len > maxn) {
        vc_fail(c, path, "has %zu elements, more than the limit of %zu", len, maxn);
        return -1;
    }
    for (size_t i = 0; i < len; i++) {
        json_t *e = json_array_get(v, i);
        if (!json_is_number(e) || !isfinite(json_number_value(e))) {
            vc_index(sub, path, i);
            vc_fail(c, sub, "must be a finite number, not %s", vc_type_name(e));
            return -1;
        }
    }
    x = malloc((len > 0 ? len : 1) * sizeof *x);
    if (x == NULL) {
        c->pr->oom = 1;
        return -1;
    }
    for (size_t i = 0; i < len; i++)
        x[i] = json_number_value(json_array_get(v, i));
    *out = x;
    *n = len;
    return 0;
}

int vc_enum(vctx *c, json_t *obj, const char *key, const char *path, const char *const *names,
            int def)
{
    char sub[API_PATH_MAX];
    const char *s = vc_string(obj, key, def >= 0 ? names[def] : NULL);

    if (s == NULL)
        return def;
    for (int k = 0; names[k] != NULL; k++) {
        if (strcmp(names[k], s) == 0)
            return k;
    }
    {
        char allowed[300];
        size_t used = 0;
        allowed[0] = '\0';
        for (int k = 0; names[k] != NULL; k++) {
            int w = snprintf(allowed + used, sizeof allowed - used, "%s\"%s\"",
                             k > 0 ? ", " : "", names[k]);
            if (w < 0 || (size_t)w >= sizeof allowed - used)
                break;
            used += (size_t)w;
        }
        vc_join(sub, path, key);
        vc_fail(c, sub, "must be one of %s", allowed);
    }
    return -1;
}

int vc_count(vctx *c, json_t *obj, const char *key, const char *path, double lo, double hi,
             double def, double *out)
{
    char sub[API_PATH_MAX];
    double x = vc_number(obj, key, def);

    *out = x;
    if (isnan(x))
        return 0;
    if (x < lo || x > hi) {
        vc_join(sub, path, key);
        if (isinf(hi))
            vc_fail(c, sub, "must be at least %.17g", lo);
        else
            vc_fail(c, sub, "must be between %.17g and %.17g", lo, hi);
        return -1;
    }
    return 0;
}
