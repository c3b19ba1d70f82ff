/* The quick reader of api/text/quickjson.h.
 *
 * Why the tree is jansson's: with the flags api/text/quickjson.h names, jansson builds an
 * object with json_object and json_object_setn_new_nocheck in the order of the text (refusing
 * a key seen before), an array with json_array_append_new, every number (integers too) as
 * json_real of strtod's value (an error when strtod overflows), a string with
 * json_stringn_nocheck of its decoded bytes, and the true/false/null singletons. This reader
 * makes the same calls in the same order. It follows the RFC 8259 grammar, which is
 * jansson's, and stops (declines) at the first byte that is not the grammar's or not in its
 * subset, so every text it accepts is one jansson accepts, read the same way, and every text
 * jansson refuses is declined. */
#include "api/text/quickjson.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "api/text/numparse.h"

int api_quick_json_enabled = 1;

typedef struct reader {
    const char *p, *end;
} reader;

/* A decoded string: its bytes at s (into the text, or a malloc'd copy when owned). */
typedef struct qstr {
    const char *s;
    size_t len;
    char *owned;
} qstr;

static int is_ws(char ch)
{
    return ch == ' ' || ch == '\n' || ch == '\r' || ch == '\t';
}

static void skip_ws(reader *r)
{
    while (r->p < r->end && is_ws(*r->p))
        r->p++;
}

static int hex_digit(char ch)
{
    if (ch >= '0' && ch <= '9')
        return ch - '0';
    if (ch >= 'a' && ch <= 'f')
        return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F')
        return ch - 'A' + 10;
    return -1;
}

/* Decodes the escapes of the string body raw[0..len) (its closing quote found, every byte
 * printable ASCII) into a malloc'd copy. Returns 0, or -1 (declined or out of memory). */
static int decode_escapes(const char *raw, size_t len, qstr *out)
{
    char *buf = malloc(len > 0 ? len : 1);
    size_t n = 0;

    if (buf == NULL)
        return -1;
    for (size_t i = 0; i < len; i++) {
        char ch = raw[i];
        if (ch != '\\') {
            buf[n++] = ch;
            continue;
        }
        if (++i >= len)
            goto decline;
        switch (raw[i]) {
        case '"': buf[n++] = '"'; break;
        case '\\': buf[n++] = '\\'; break;
        case '/': buf[n++] = '/'; break;
        case 'b': buf[n++] = '\b'; break;
        case 'f': buf[n++] = '\f'; break;
        case 'n': buf[n++] = '\n'; break;
        case 'r': buf[n++] = '\r'; break;
        case 't': buf[n++] = '\t'; break;
        case 'u': {
            int cp = 0;
            if (len - i < 5)
                goto decline;
            for (int k = 1; k <= 4; k++) {
                int d = hex_digit(raw[i + (size_t)k]);
                if (d < 0)
                    goto decline;
                cp = cp * 16 + d;
            }
            /* one ASCII byte; NUL (a key may not hold it) and longer code points are left
             * to jansson */
            if (cp == 0 || cp >= 0x80)
                goto decline;
            buf[n++] = (char)cp;
            i += 4;
            break;
        }
        default:
            goto decline;
        }
    }
    out->s = buf;
    out->len = n;
    out->owned = buf;
    return 0;
decline:
    free(buf);
    return -1;
}

/* Reads the string whose opening quote is at r->p. Returns 0 (r->p past the closing quote),
 * or -1 (declined: a control character, a byte above 0x7f, no closing quote, an escape
 * outside the subset; or out of memory). */
static int read_string(reader *r, qstr *out)
{
    const char *start = r->p + 1, *p = start;
    int escapes = 0;

    out->owned = NULL;
    while (p < r->end) {
        unsigned char ch = (unsigned char)*p;
        if (ch == '"')
            break;
        if (ch < 0x20 || ch >= 0x80)
            return -1;
        if (ch == '\\') {
            escapes = 1;
            p++; /* the escaped character is no closing quote; checked by decode_escapes */
            if (p >= r->end || (unsigned char)*p < 0x20 || (unsigned char)*p >= 0x80)
                return -1;
        }
        p++;
    }
    if (p >= r->end)
        return -1;
    r->p = p + 1;
    if (!escapes) {
        out->s = start;
        out->len = (size_t)(p - start);
        return 0;
    }
    return decode_escapes(start, (size_t)(p - start), out);
}

static json_t *read_value(reader *r, int depth);

/* The object opening at r->p; NULL when declined. */
static json_t *read_object(reader *r, int depth)
{
    json_t *obj = json_object();

    if (obj == NULL)
        return NULL;
    r->p++;
    skip_ws(r);
    if (r->p < r->end && *r->p == '}') {
        r->p++;
        return obj;
    }
    for (;;) {
        qstr key;
        json_t *v;
        if (r->p >= r->end || *r->p != '"' || read_string(r, &key) != 0)
            goto decline;
        skip_ws(r);
        if (r->p >= r->end || *r->p != ':') {
            free(key.owned);
            goto decline;
        }
        r->p++;
        skip_ws(r);
        v = read_value(r, depth);
        if (v == NULL) {
            free(key.owned);
            goto decline;
        }
        if (json_object_getn(obj, key.s, key.len) != NULL) {
            /* a duplicate: jansson's error to report */
            json_decref(v);
            free(key.owned);
            goto decline;
        }
        /* takes v, also on failure */
        int err = json_object_setn_new_nocheck(obj, key.s, key.len, v);
        free(key.owned);
        if (err != 0)
            goto decline;
        skip_ws(r);
        if (r->p >= r->end)
            goto decline;
        if (*r->p == '}') {
            r->p++;
            return obj;
        }
        if (*r->p != ',')
            goto decline;
        r->p++;
        skip_ws(r);
    }
decline:
    json_decref(obj);
    return NULL;
}

/* The array opening at r->p; NULL when declined. */
static json_t *read_array(reader *r, int depth)
{
    json_t *arr = json_array();

    if (arr == NULL)
        return NULL;
    r->p++;
    skip_ws(r);
    if (r->p < r->end && *r->p == ']') {
        r->p++;
        return arr;
    }
    for (;;) {
        json_t *v = read_value(r, depth);
        /* json_array_append_new takes v, also on failure */
        if (v == NULL || json_array_append_new(arr, v) != 0)
            goto decline;
        skip_ws(r);
        if (r->p >= r->end)
            goto decline;
        if (*r->p == ']') {
            r->p++;
            return arr;
        }
        if (*r->p != ',')
            goto decline;
        r->p++;
        skip_ws(r);
    }
decline:
    json_decref(arr);
    return NULL;
}

/* 1 when the text at r->p starts with the literal word (and then moves past it), else 0.
 * What follows is checked by the caller (a delimiter must). */
static int literal(reader *r, const char *word, size_t len)
{
    if ((size_t)(r->end - r->p) < len || memcmp(r->p, word, len) != 0)
        return 0;
    r->p += len;
    return 1;
}

/* The value starting at r->p (no whitespace before it), at nesting depth; NULL when
 * declined. */
static json_t *read_value(reader *r, int depth)
{
    if (r->p >= r->end)
        return NULL;
    switch (*r->p) {
    case '{':
        return depth >= API_QUICK_DEPTH_MAX ? NULL : read_object(r, depth + 1);
    case '[':
        return depth >= API_QUICK_DEPTH_MAX ? NULL : read_array(r, depth + 1);
    case '"': {
        qstr s;
        json_t *v;
        if (read_string(r, &s) != 0)
            return NULL;
        v = json_stringn_nocheck(s.s, s.len);
        free(s.owned);
        return v;
    }
    case 't':
        return literal(r, "true", 4) ? json_true() : NULL;
    case 'f':
        return literal(r, "false", 5) ? json_false() : NULL;
    case 'n':
        return literal(r, "null", 4) ? json_null() : NULL;
    default: {
        double x;
        long n = api_parse_number(r->p, r->end, &x);
        /* not a number, or one jansson refuses as overflowing (or out of memory) */
        if (n <= 0 || !isfinite(x))
            return NULL;
        r->p += n;
        return json_real(x);
    }
    }
}

json_t *api_quick_load(const char *text, size_t len)
{
    reader r;
    json_t *root;

    if (!api_quick_json_enabled)
        return NULL;
    r.p = text;
    r.end = text + len;
    skip_ws(&r);
    root = read_value(&r, 0);
    if (root == NULL)
        return NULL;
    skip_ws(&r);
    if (r.p != r.end) {
        /* something after the value: jansson's "end of file expected" */
        json_decref(root);
        return NULL;
    }
    return root;
}
