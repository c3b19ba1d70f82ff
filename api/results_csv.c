/* CSV output of a result: one header row naming the columns the analysis registered (axis
 * first), then one row per sample, CRLF line ends (RFC 4180). Numbers in the shortest
 * round-trip form; non-finite values and the rows past a shorter column's end are empty
 * cells. */
#include <math.h>

#include "api/internal.h"

int res_finish_csv(result *r, char **body, size_t *len)
{
    api_buf b;
    size_t rows = 0;

    api_buf_init(&b, 0);
    for (size_t c = 0; c < r->ncols; c++) {
        if (c > 0)
            api_buf_append(&b, ",", 1);
        api_buf_csv_field(&b, r->cols[c].name);
        if (r->cols[c].n > rows)
            rows = r->cols[c].n;
    }
    api_buf_append(&b, "\r\n", 2);
    for (size_t k = 0; k < rows && !b.failed; k++) {
        for (size_t c = 0; c < r->ncols; c++) {
            if (c > 0)
                api_buf_append(&b, ",", 1);
            /* shorter columns (another axis) leave empty cells; non-finite cells are empty */
            if (k < r->cols[c].n && isfinite(r->cols[c].x[k]))
                api_buf_double(&b, r->cols[c].x[k]);
        }
        api_buf_append(&b, "\r\n", 2);
    }
    *body = api_buf_take(&b, len);
    return *body != NULL && !r->oom ? 0 : -1;
}
