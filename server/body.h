/* An immutable, reference-counted reply body: one allocation of bytes shared by the memory
 * cache, the responses being sent and the cache writer's queue, so that a result is never
 * copied between them. The bytes never change after creation; the last release frees them.
 * References may be taken and released from any thread. */
#ifndef LTI_SERVER_BODY_H
#define LTI_SERVER_BODY_H

#include <stdatomic.h>
#include <stddef.h>

typedef struct srv_body {
    atomic_size_t refs;
    size_t len;
    const char *bytes;   /* len bytes, then a NUL */
    char *owned;         /* an adopted buffer (freed with the body), or NULL */
    char inline_bytes[]; /* bytes point here for a copy */
} srv_body;

/* A body holding a copy of len bytes (NUL-terminated after them), with one reference held
 * by the caller. NULL when out of memory. */
srv_body *srv_body_copy(const void *bytes, size_t len);
/* A body that takes over a malloc'd buffer of len bytes followed by a NUL, with one reference
 * held by the caller; the buffer is freed with the body. NULL when out of memory: the buffer
 * then still belongs to the caller. */
srv_body *srv_body_adopt(char *bytes, size_t len);
/* Takes another reference to b (not NULL). Returns b. */
srv_body *srv_body_ref(srv_body *b);
/* Drops one reference; the last frees the body. NULL is fine. */
void srv_body_release(srv_body *b);

#endif
