/* Canonical JSON: one spelling for every JSON value, so that two texts that mean the same
 * value give the same bytes (and so the same digest). Keys sorted by their bytes, numbers as
 * api_fmt_double writes them, no whitespace, strings escaped minimally. */
#ifndef LTI_API_TEXT_CANON_H
#define LTI_API_TEXT_CANON_H

#include <jansson.h>

#include "api/text/buf.h"

/* Appends the canonical text of v to b: objects with their members sorted by the bytes of
 * their keys (keys must be unique, as JSON_REJECT_DUPLICATES makes them), numbers (integers
 * and reals alike) as api_fmt_double writes them, a packed array (api/text/fastjson.h) as the
 * array of its numbers, strings with only '"', '\' and control characters escaped (\b \f \n
 * \r \t, else \u00XX), no whitespace. Returns 0, or -1 when memory runs out or b passes its
 * cap (b is then failed and freed, as api/text/buf.h says). v stays the caller's. */
int api_canon_write(api_buf *b, const json_t *v);

#endif
