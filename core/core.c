/* The out-of-line part of core.h: the descriptions of the error codes and the process-wide
 * set-up of the numerical libraries. */
#include "core/core.h"

#include <cblas.h>

const char *core_strerror(int err)
{
    switch (err) {
    case CORE_OK: return "success";
    case CORE_EINVAL: return "invalid argument";
    case CORE_ENOMEM: return "out of memory";
    case CORE_ENUMERIC: return "numerical method failed";
    case CORE_ECANCELED: return "cancelled";
    case CORE_EUNSTABLE: return "model is not stable";
    case CORE_EIMPROPER: return "improper transfer function";
    case CORE_ESINGULAR: return "singular matrix";
    default: return "unknown error";
    }
}

void core_runtime_init(void)
{
    openblas_set_num_threads(1);
}
