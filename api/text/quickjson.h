/* A quick reader for the small, plain request bodies nearly every client sends.
 *
 * jansson reads a body character by character through a token buffer and hands every number
 * to strtod through a locale-fixing copy: for a small bode request that is most of the time
 * spent preparing it. api_quick_load reads the same text in one pass and builds the same
 * jansson tree (the same types, values, key order; numbers by api_parse_number, which rounds
 * as strtod does), but only for documents inside a plain subset of JSON; for anything else it
 * declines, and the caller hands the text to jansson, which then also reports any error with
 * its own message, line and column. */
#ifndef LTI_API_TEXT_QUICKJSON_H
#define LTI_API_TEXT_QUICKJSON_H

#include <jansson.h>
#include <stddef.h>

/* Nesting deeper than this is declined. */
#define API_QUICK_DEPTH_MAX 64

/* Parses text[0..len) into the tree json_loadb(text, len, JSON_REJECT_DUPLICATES |
 * JSON_DECODE_ANY | JSON_ALLOW_NUL | JSON_DECODE_INT_AS_REAL, ...) gives, when the text is
 * valid JSON within the subset: strings of printable ASCII with the escapes \" \\ \/ \b \f \n
 * \r \t and \u0001..\u007f, numbers that do not overflow, no duplicate keys, at most
 * API_QUICK_DEPTH_MAX levels. Returns the tree (the caller owns one reference), or NULL when
 * it declines (outside the subset, or not valid JSON) or runs out of memory: then the caller
 * asks jansson. */
json_t *api_quick_load(const char *text, size_t len);

/* 1 (default): api_quick_load reads; 0: it declines every text, so the caller's jansson
 * reads them all. For tests that compare the two; not to be changed while a load runs. */
extern int api_quick_json_enabled;

#endif
