/* The large-numeric-array fast path of api/text/fastjson.h.
 *
 * Why the substitution cannot change what jansson reports: a placeholder replaces an array
 * only where the scan has seen a container open and, before the "[", a ":" in an object, a
 * "[" or a "," in an array. If the text up to there is a valid JSON prefix, jansson parses
 * the array as a value there and goes on exactly as the scan did; if it is not, jansson stops
 * at the first fault, before the array, with a token that ends before it. The array itself
 * is valid (only numbers checked against the JSON grammar, none overflowing), and the
 * placeholder keeps every byte offset and newline, hence every line and column after it. */
#include "api/text/fastjson.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "api/text/numparse.h"

int api_fast_json_enabled = 1;

/* Containers deeper than this end the scan (jansson then reads the rest as usual). */
#define SCAN_DEPTH_MAX 256
/* The placeholder: a string "\u0001<index>" (the escape cannot be in the body, see below). */
#define MARK_ESCAPE "\\u0001"
#define MARK_CHAR '\001'

static int is_ws(char ch)
{
    return ch == ' ' || ch == '\n' || ch == '\r' || ch == '\t';
}

/* Does body spell MARK_ESCAPE anywhere? */
static int contains_mark(const char *body, size_t len)
{
    size_t mlen = strlen(MARK_ESCAPE);
    const char *p = body, *end = body + len;

    while (p < end) {
        const char *b = memchr(p, '\\', (size_t)(end - p));
        if (b == NULL)
            return 0;
        if ((size_t)(end - b) >= mlen && memcmp(b, MARK_ESCAPE, mlen) == 0)
            return 1;
        p = b + 1;
    }
    return 0;
}

void api_fast_free(api_fast_arrays *fa)
{
    for (size_t i = 0; i < fa->count; i++)
        free(fa->x[i]);
    free(fa->x);
    free(fa->n);
    for (int k = 0; k < 4; k++)
        free(fa->span[k]);
    free(fa->text);
    memset(fa, 0, sizeof *fa);
}

/* Reads the flat array of numbers opening at s[0] == '[' into *buf (grown as needed, *cap
 * doubles). Returns its byte length with *n the count, 0 when it is not such an array, -1 when
 * out of memory. */
static long read_array(const char *s, const char *end, double **buf, size_t *cap, size_t *n)
{
    const char *p = s + 1;

    *n = 0;
    while (p < end && is_ws(*p))
        p++;
    if (p < end && *p == ']')
        return (long)(p + 1 - s);
    for (;;) {
        double x;
        long k = api_parse_number(p, end, &x);
        if (k < 0)
            return -1;
        if (k == 0 || !isfinite(x))
            return 0;
        if (*n == *cap) {
            size_t ncap = *cap > 0 ? 2 * *cap : 1024;
            double *nb = realloc(*buf, ncap * sizeof *nb);
            if (nb == NULL)
                return -1;
            *buf = nb;
            *cap = ncap;
        }
        (*buf)[(*n)++] = x;
        p += k;
        while (p < end && is_ws(*p))
            p++;
        if (p >= end)
            return 0;
        if (*p == ']')
            return (long)(p + 1 - s);
        if (*p != ',')
            return 0;
        p++;
        while (p < end && is_ws(*p))
            p++;
    }
}

/* Writes the placeholder of array idx into out (at least 32 bytes); returns its length. */
static size_t make_mark(char *out, size_t idx)
{
    char digits[24];
    size_t nd = 0, mlen = 0;

    do {
        digits[nd++] = (char)('0' + idx % 10);
        idx /= 10;
    } while (idx > 0);
    out[mlen++] = '"';
    memcpy(out + mlen, MARK_ESCAPE, strlen(MARK_ESCAPE));
    mlen += strlen(MARK_ESCAPE);
    while (nd > 0)
        out[mlen++] = digits[--nd];
    out[mlen++] = '"';
    return mlen;
}

/* Keeps buf[0..n) as array number fa->count, whose text is body[off, off + alen): the text
 * up to it (from *copied on) and its placeholder go to fa->text. Returns 0 or -1 when out of
 * memory. */
static int keep_array(api_fast_arrays *fa, const char *body, size_t blen, size_t *copied,
                      size_t off, size_t alen, double **buf, size_t *bufcap, size_t n)
{
    double *x;
    char mark[32];
    size_t mlen;

    assert(off >= *copied && off + alen <= blen);
    if (fa->text == NULL) {
        /* the placeholders are shorter than the arrays: the body's size is enough */
        fa->text = malloc(blen > 0 ? blen : 1);
        if (fa->text == NULL)
            return -1;
        fa->len = 0;
    }
    if (fa->count == fa->cap) {
        size_t ncap = fa->cap > 0 ? 2 * fa->cap : 8;
        double **nx = realloc(fa->x, ncap * sizeof *nx);
        size_t *nn;
        if (nx == NULL)
            return -1;
        fa->x = nx;
        nn = realloc(fa->n, ncap * sizeof *nn);
        if (nn == NULL)
            return -1;
        fa->n = nn;
        for (int k = 0; k < 4; k++) {
            size_t *ns = realloc(fa->span[k], ncap * sizeof *ns);
            if (ns == NULL)
                return -1;
            fa->span[k] = ns;
        }
        fa->cap = ncap;
    }
    mlen = make_mark(mark, fa->count);
    assert(mlen <= alen);
    memcpy(fa->text + fa->len, body + *copied, off - *copied);
    fa->len += off - *copied;
    fa->span[0][fa->count] = off;
    fa->span[1][fa->count] = alen;
    fa->span[2][fa->count] = fa->len;
    fa->span[3][fa->count] = mlen;
    memcpy(fa->text + fa->len, mark, mlen);
    fa->len += mlen;
    *copied = off + alen;
    /* the buffer becomes the array's; a large one is trimmed to size */
    x = *buf;
    if (*bufcap > n + n / 4) {
        double *t = realloc(x, n * sizeof *t);
        if (t != NULL)
            x = t;
    }
    fa->x[fa->count] = x;
    fa->n[fa->count] = n;
    fa->count++;
    *buf = NULL;
    *bufcap = 0;
    return 0;
}

int api_fast_scan(const char *body, size_t len, api_fast_arrays *fa)
{
    char stack[SCAN_DEPTH_MAX];
    int depth = 0;
    char prev = 0;   /* the last structural character, or 'v' after a scalar, '"' a string */
    const char *end = body + len;
    double *buf = NULL;
    size_t bufcap = 0;
    size_t i = 0, copied = 0;

    memset(fa, 0, sizeof *fa);
    if (!api_fast_json_enabled || len < 2 * API_FAST_MIN_ELEMS)
        return 0;
    /* a body that spells the placeholder's escape could forge one */
    if (contains_mark(body, len))
        return 0;
    while (i < len) {
        char ch = body[i];
        if (is_ws(ch)) {
            i++;
            continue;
        }
        switch (ch) {
        case '"': {
            size_t j = i + 1;
            while (j < len && body[j] != '"')
                j += body[j] == '\\' ? 2 : 1;
            if (j >= len)
                goto done;
            prev = '"';
            i = j + 1;
            continue;
        }
        case '{':
            if (depth == SCAN_DEPTH_MAX)
                goto done;
            stack[depth++] = '{';
            prev = '{';
            i++;
            continue;
        case '[': {
            int value_here = depth > 0 && ((prev == ':' && stack[depth - 1] == '{') ||
                                           prev == '[' ||
                                           (prev == ',' && stack[depth - 1] == '['));
            if (value_here) {
                size_t n = 0;
                long alen = read_array(body + i, end, &buf, &bufcap, &n);
                if (alen < 0)
                    goto oom;
                if (alen > 0) {
                    if (n >= API_FAST_MIN_ELEMS) {
                        if (keep_array(fa, body, len, &copied, i, (size_t)alen, &buf, &bufcap,
                                       n) != 0)
                            goto oom;
                    }
                    prev = ']';
                    i += (size_t)alen;
                    continue;
                }
            }
            if (depth == SCAN_DEPTH_MAX)
                goto done;
            stack[depth++] = '[';
            prev = '[';
            i++;
            continue;
        }
        case '}':
        case ']':
            if (depth == 0)
                goto done;
            depth--;
            prev = ']';
            i++;
            continue;
        case ':':
        case ',':
            prev = ch;
            i++;
            continue;
        default:
            /* a literal or a number (or garbage jansson will report): up to a delimiter */
            while (i < len && !is_ws(body[i]) && body[i] != ',' && body[i] != ':' &&
                   body[i] != ']' && body[i] != '}' && body[i] != '[' && body[i] != '{' &&
                   body[i] != '"')
                i++;
            prev = 'v';
            continue;
        }
    }
done:
    free(buf);
    if (fa->text != NULL) {
        memcpy(fa->text + fa->len, body + copied, len - copied);
        fa->len += len - copied;
    }
    return 0;
oom:
    free(buf);
    api_fast_free(fa);
    return -1;
}

/* The array index a placeholder string stands for, or -1 when s is not one. */
static long mark_index(const json_t *v, const api_fast_arrays *fa)
{
    const char *s = json_string_value(v);
    size_t n = json_string_length(v);
    size_t idx = 0;

    if (n < 2 || s[0] != MARK_CHAR)
        return -1;
    for (size_t i = 1; i < n; i++) {
        if (s[i] < '0' || s[i] > '9')
            return -1;
        idx = idx * 10 + (size_t)(s[i] - '0');
        if (idx >= fa->count)
            return -1;
    }
    return (long)idx;
}

static json_t *make_array(const double *x, size_t n)
{
    json_t *a = json_array();

    if (a == NULL)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        if (json_array_append_new(a, json_real(x[i])) != 0) {
            json_decref(a);
            return NULL;
        }
    }
    return a;
}

/* A packed array: a jansson string of PACK_HEAD_LEN header bytes (the first PACK_FIRST, a
 * byte that no valid UTF-8 holds, so that no parsed string and no string made by
 * json_string can look like one) followed by the doubles' bytes. */
#define PACK_FIRST '\xff'
#define PACK_HEAD "\xffpacked"
#define PACK_HEAD_LEN 8

static json_t *make_packed(const double *x, size_t n)
{
    size_t len = PACK_HEAD_LEN + n * sizeof *x;
    char *s = malloc(len);
    json_t *v;

    if (s == NULL)
        return NULL;
    memcpy(s, PACK_HEAD, PACK_HEAD_LEN);
    if (n > 0)
        memcpy(s + PACK_HEAD_LEN, x, n * sizeof *x);
    v = json_stringn_nocheck(s, len);
    free(s);
    return v;
}

int api_fast_packed(const json_t *v, size_t *n)
{
    const char *s;
    size_t len;

    if (!json_is_string(v))
        return 0;
    s = json_string_value(v);
    len = json_string_length(v);
    if (len < PACK_HEAD_LEN || s[0] != PACK_FIRST || memcmp(s, PACK_HEAD, PACK_HEAD_LEN) != 0 ||
        (len - PACK_HEAD_LEN) % sizeof(double) != 0)
        return 0;
    if (n != NULL)
        *n = (len - PACK_HEAD_LEN) / sizeof(double);
    return 1;
}

double api_fast_packed_at(const json_t *v, size_t i)
{
    double x;

    assert(api_fast_packed(v, NULL));
    memcpy(&x, json_string_value(v) + PACK_HEAD_LEN + i * sizeof x, sizeof x);
    return x;
}

void api_fast_packed_copy(const json_t *v, double *out)
{
    size_t n = 0;
    int packed = api_fast_packed(v, &n);

    assert(packed);
    if (packed && n > 0)
        memcpy(out, json_string_value(v) + PACK_HEAD_LEN, n * sizeof *out);
}

/* Is key one of the NULL-terminated list (a NULL list holds nothing)? */
static int listed(const char *const *list, const char *key)
{
    if (list == NULL)
        return 0;
    for (size_t k = 0; list[k] != NULL; k++) {
        if (strcmp(list[k], key) == 0)
            return 1;
    }
    return 0;
}

/* The replacement for v when it is a placeholder (NULL otherwise): packed when pack, else a
 * jansson array; *err set when out of memory. */
static json_t *replacement(const json_t *v, const api_fast_arrays *fa, int pack, int *err)
{
    long idx;
    json_t *a;

    if (!json_is_string(v))
        return NULL;
    idx = mark_index(v, fa);
    if (idx < 0)
        return NULL;
    a = pack ? make_packed(fa->x[idx], fa->n[idx]) : make_array(fa->x[idx], fa->n[idx]);
    if (a == NULL)
        *err = 1;
    return a;
}

/* in_array: v is the value of one of places->array_keys; no_pack: v is under one of
 * places->plain_keys */
static int restore(json_t *v, const api_fast_arrays *fa, const api_fast_places *places,
                   int in_array, int no_pack)
{
    int err = 0;

    if (json_is_object(v)) {
        const char *key;
        json_t *x;
        json_object_foreach(v, key, x) {
            int sub_no_pack = no_pack || listed(places->plain_keys, key);
            json_t *a = replacement(x, fa, !sub_no_pack && listed(places->keys, key), &err);
            if (err)
                return -1;
            if (a != NULL) {
                /* replacing an existing key keeps its place in the order */
                if (json_object_set_new(v, key, a) != 0)
                    return -1;
            } else if (restore(x, fa, places, listed(places->array_keys, key), sub_no_pack) !=
                       0) {
                return -1;
            }
        }
    } else if (json_is_array(v)) {
        for (size_t i = 0; i < json_array_size(v); i++) {
            json_t *x = json_array_get(v, i);
            json_t *a = replacement(x, fa, in_array && !no_pack, &err);
            if (err)
                return -1;
            if (a != NULL) {
                if (json_array_set_new(v, i, a) != 0)
                    return -1;
            } else if (restore(x, fa, places, 0, no_pack) != 0) {
                return -1;
            }
        }
    }
    return 0;
}

void api_fast_error_place(const api_fast_arrays *fa, const char *body, size_t len,
                          json_error_t *err)
{
    size_t pos, shift = 0, line = 1, col = 0;
    size_t k;

    if (fa->count == 0 || err->position < 0 || (size_t)err->position <= fa->span[2][0])
        return;
    pos = (size_t)err->position;
    for (k = 0; k < fa->count && fa->span[2][k] < pos; k++) {
        size_t mend = fa->span[2][k] + fa->span[3][k];
        if (pos >= mend)
            shift = fa->span[0][k] + fa->span[1][k] - mend;
        else
            shift = fa->span[0][k] - fa->span[2][k]; /* inside a placeholder */
    }
    pos += shift;
    if (pos > len)
        pos = len;
    /* jansson's count: lines by newlines, columns by characters (not UTF-8 continuation
     * bytes); everything before an error is valid UTF-8 */
    for (size_t i = 0; i < pos; i++) {
        unsigned char ch = (unsigned char)body[i];
        if (ch == '\n') {
            line++;
            col = 0;
        } else if (ch < 0x80 || ch > 0xBF) {
            col++;
        }
    }
    err->line = (int)line;
    err->column = (int)col;
    err->position = (int)pos;
}

int api_fast_restore(json_t *root, api_fast_arrays *fa, const api_fast_places *places)
{
    if (fa->count == 0)
        return 0;
    assert(root != NULL && places != NULL);
    return restore(root, fa, places, 0, 0);
}
