/* The canonical JSON writer of api/text/canon.h: numbers as api_fmt_double writes them (so 1,
 * 1.0 and 1e0 are one spelling), keys sorted by their bytes, no whitespace. api/api.c makes
 * cache keys from the canonical text of a request, so two requests that mean the same get
 * the same key. */
#include "api/text/canon.h"

#include <stdlib.h>
#include <string.h>

#include "api/text/fastjson.h"

typedef struct key_ref {
    const char *key;
    size_t len;
    json_t *value;
} key_ref;

static int key_cmp(const void *a, const void *b)
{
    const key_ref *x = a, *y = b;
    size_t n = x->len < y->len ? x->len : y->len;
    int c = memcmp(x->key, y->key, n);
    if (c != 0)
        return c;
    return x->len < y->len ? -1 : x->len > y->len;
}

/* Objects of up to this many members sort their keys on the stack, by insertion (requests
 * have a handful of keys a level); larger ones by qsort on the heap. Object keys are unique
 * (duplicates are refused when parsing), so both give the one order key_cmp defines. */
#define SMALL_OBJECT 16

static void sort_keys(key_ref *keys, size_t n)
{
    if (n > SMALL_OBJECT) {
        qsort(keys, n, sizeof *keys, key_cmp);
        return;
    }
    for (size_t i = 1; i < n; i++) {
        key_ref x = keys[i];
        size_t j = i;
        while (j > 0 && key_cmp(&keys[j - 1], &x) > 0) {
            keys[j] = keys[j - 1];
            j--;
        }
        keys[j] = x;
    }
}

static void write_string(api_buf *b, const char *s, size_t len)
{
    static const char hex[] = "0123456789abcdef";
    size_t run = 0;

    api_buf_append(b, "\"", 1);
    for (size_t i = 0; i < len; i++) {
        unsigned char ch = (unsigned char)s[i];
        const char *esc = NULL;
        char u[7];
        if (ch >= 0x20 && ch != '"' && ch != '\\')
            continue;
        api_buf_append(b, s + run, i - run);
        run = i + 1;
        switch (ch) {
        case '"': esc = "\\\""; break;
        case '\\': esc = "\\\\"; break;
        case '\b': esc = "\\b"; break;
        case '\f': esc = "\\f"; break;
        case '\n': esc = "\\n"; break;
        case '\r': esc = "\\r"; break;
        case '\t': esc = "\\t"; break;
        default:
            u[0] = '\\';
            u[1] = 'u';
            u[2] = '0';
            u[3] = '0';
            u[4] = hex[ch >> 4];
            u[5] = hex[ch & 15];
            u[6] = '\0';
            esc = u;
        }
        api_buf_puts(b, esc);
    }
    api_buf_append(b, s + run, len - run);
    api_buf_append(b, "\"", 1);
}

int api_canon_write(api_buf *b, const json_t *v)
{
    size_t n_packed = 0;

    switch (json_typeof(v)) {
    case JSON_OBJECT: {
        size_t n = json_object_size(v), k = 0;
        key_ref small[SMALL_OBJECT];
        key_ref *keys = small;
        void *it;
        if (n > SMALL_OBJECT) {
            keys = malloc(n * sizeof *keys);
            if (keys == NULL) {
                api_buf_free(b);
                b->failed = 1;
                return -1;
            }
        }
        for (it = json_object_iter((json_t *)v); it != NULL && k < n;
             it = json_object_iter_next((json_t *)v, it)) {
            keys[k].key = json_object_iter_key(it);
            keys[k].len = json_object_iter_key_len(it);
            keys[k].value = json_object_iter_value(it);
            k++;
        }
        sort_keys(keys, k);
        api_buf_append(b, "{", 1);
        for (size_t i = 0; i < k; i++) {
            if (i > 0)
                api_buf_append(b, ",", 1);
            write_string(b, keys[i].key, keys[i].len);
            api_buf_append(b, ":", 1);
            api_canon_write(b, keys[i].value);
        }
        api_buf_append(b, "}", 1);
        if (keys != small)
            free(keys);
        break;
    }
    case JSON_ARRAY:
        api_buf_append(b, "[", 1);
        for (size_t i = 0; i < json_array_size(v); i++) {
            if (i > 0)
                api_buf_append(b, ",", 1);
            api_canon_write(b, json_array_get(v, i));
        }
        api_buf_append(b, "]", 1);
        break;
    case JSON_STRING:
        if (api_fast_packed(v, &n_packed)) {
            /* the array of numbers it stands for, as written below for a jansson array */
            api_buf_append(b, "[", 1);
            for (size_t i = 0; i < n_packed; i++) {
                if (i > 0)
                    api_buf_append(b, ",", 1);
                api_buf_double(b, api_fast_packed_at(v, i));
            }
            api_buf_append(b, "]", 1);
            break;
        }
        write_string(b, json_string_value(v), json_string_length(v));
        break;
    case JSON_INTEGER:
    case JSON_REAL:
        api_buf_double(b, json_number_value(v));
        break;
    case JSON_TRUE:
        api_buf_puts(b, "true");
        break;
    case JSON_FALSE:
        api_buf_puts(b, "false");
        break;
    case JSON_NULL:
        api_buf_puts(b, "null");
        break;
    }
    return b->failed ? -1 : 0;
}
