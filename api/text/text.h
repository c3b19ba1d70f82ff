/* api/text: the room of number and JSON text machinery that the contract is written with.
 * It knows JSON, numbers and bytes, and nothing of requests, analyses or results: no file
 * here includes a header from api/ outside api/text/ (see api/text/README.md).
 *
 *   buf.h        api_buf: a growable byte buffer with a hard cap that frees itself on
 *                failure, appenders for bytes, numbers, JSON string literals and CSV fields,
 *                and api_buf_take that hands the bytes out
 *   numfmt.h     api_fmt_double(s): the shortest decimal that reads back as the same double,
 *                in JavaScript's layout (JSON.stringify), one number or a comma-joined array
 *   numparse.h   api_parse_number: a JSON number's text to the correctly rounded double
 *   quickjson.h  api_quick_load: a one-pass reader of plain JSON into the tree jansson would
 *                build, declining anything outside its subset
 *   fastjson.h   api_fast_*: large flat arrays of numbers read ahead of jansson and kept as
 *                packed doubles at the places the caller names
 *   canon.h      api_canon_write: one canonical text for every JSON value
 *
 * Each header states the contract of its functions; this one includes them all, for the
 * contract (api/internal.h) and anyone else who uses the room as one piece. Inside the
 * room a file includes only the headers it needs, so that how the pieces lean on each other
 * (buf on numfmt, canon on buf and fastjson, fastjson and quickjson on numparse) stays in
 * plain sight. */
#ifndef LTI_API_TEXT_TEXT_H
#define LTI_API_TEXT_TEXT_H

#include "api/text/buf.h"
#include "api/text/canon.h"
#include "api/text/fastjson.h"
#include "api/text/numfmt.h"
#include "api/text/numparse.h"
#include "api/text/quickjson.h"

#endif
