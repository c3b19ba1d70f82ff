/* A fast path for large arrays of numbers in request bodies.
 *
 * jansson reads every number with strtod and gives each its own allocation, which dominates
 * the reading of a request of a million samples. Before jansson sees the body,
 * api_fast_scan finds every flat array of at least API_FAST_MIN_ELEMS JSON numbers (only
 * numbers, commas and whitespace between "[" and "]") standing where a value may stand, reads
 * its numbers with api_parse_number, and hands jansson a copy of the body in which each such
 * array is replaced by a short placeholder string. api_fast_restore then puts the arrays back
 * into the tree as jansson would have built them, and api_fast_error_place maps the place of
 * a jansson error back to the body, so that messages, lines and columns are unchanged. Anything unusual (an array with any other value, a number that overflows,
 * a body that contains the placeholder's escape) leaves the text to jansson. */
#ifndef LTI_API_TEXT_FASTJSON_H
#define LTI_API_TEXT_FASTJSON_H

#include <jansson.h>
#include <stddef.h>

#define API_FAST_MIN_ELEMS 64

typedef struct api_fast_arrays {
    char *text;       /* the body with placeholders for the arrays (owned); NULL: none found */
    size_t len;
    double **x;       /* x[i]: the numbers of array i (owned) */
    size_t *n;
    /* array i: span[0][i], span[1][i] its offset and length in the body; span[2][i],
     * span[3][i] its placeholder's in text */
    size_t *span[4];
    size_t count, cap;
} api_fast_arrays;

/* Scans body[0..len) as described above into *fa (zeroed first). Returns 0, or -1 when out
 * of memory (fa then empty: the caller may go on with the plain body). fa->text == NULL:
 * nothing was replaced. Whatever fa holds is fa's, freed by api_fast_free; body stays the
 * caller's and is not kept. */
int api_fast_scan(const char *body, size_t len, api_fast_arrays *fa);

/* Where api_fast_restore may leave an array packed: the caller names the places whose
 * readers take a packed array as the array of its numbers; everywhere else it becomes a
 * jansson array. Each list is NULL-terminated; a NULL list names nothing. */
typedef struct api_fast_places {
    const char *const *keys;        /* the value of one of these object keys */
    const char *const *array_keys;  /* each element of the array that is the value of one */
    const char *const *plain_keys;  /* nothing anywhere under one of these stays packed */
} api_fast_places;

/* Replaces the placeholders in root (parsed from fa->text): by packed arrays (see
 * api_fast_packed) at the places *places names, elsewhere by jansson arrays of reals. The
 * replacements are copies that root owns; fa keeps its arrays (api_fast_free). Returns 0, or -1 when
 * out of memory (root is then partly restored: the caller drops it). */
int api_fast_restore(json_t *root, api_fast_arrays *fa, const api_fast_places *places);

/* Corrects err (from parsing fa->text) to the line, column and position in body[0..len)
 * that jansson would have reported for the body itself. Cannot fail. */
void api_fast_error_place(const api_fast_arrays *fa, const char *body, size_t len,
                          json_error_t *err);

/* Frees what fa holds and zeroes it (a zeroed fa may be freed again). Cannot fail. */
void api_fast_free(api_fast_arrays *fa);

/* Packed arrays: a JSON array of numbers the fast path left as its doubles (a jansson string
 * no parsed text can produce). Whatever reads a tree restored here must treat one as the
 * array of its numbers (type, size, elements, canonical text).
 * api_fast_packed: 1 when v is one (then *n, if n is not NULL, its length), else 0.
 * api_fast_packed_at: its element i (< length). api_fast_packed_copy: all its elements into
 * out (room for its length). None can fail; v is only read, and stays the caller's. */
int api_fast_packed(const json_t *v, size_t *n);
double api_fast_packed_at(const json_t *v, size_t i);
void api_fast_packed_copy(const json_t *v, double *out);

/* 1 (default): api_fast_scan looks for arrays; 0: it finds none, so the caller's text goes
 * to jansson as it is. For tests that compare the two; not to be changed while a scan runs. */
extern int api_fast_json_enabled;

#endif
