/* An immutable, reference-counted reply body: one allocation of bytes shared by the memory
 * cache, the responses being sent and the cache writer's queue, so that a result is never
 * copied between them. The bytes never change after creation; the last release frees them.
 * References may be taken and released from any thread. */
#ifndef LTI_SERVER_BODY_H
#define LTI_SERVER_BODY_H

#include <stdatomic.h>
#include <stddef.h>

struct srv_body_home;

typedef struct srv_body {
    atomic_size_t refs;
    size_t len;
    const char *bytes;   /* len bytes, then a NUL */
    char *owned;         /* an adopted buffer (freed with the body), or NULL */
    struct srv_body_home *home; /* where the last release sends it back, or NULL */
    struct srv_body *next;      /* in its home's list, once released */
    char inline_bytes[]; /* bytes point here for a copy */
} srv_body;

/* Where the bodies one thread adopted go when their last reference is released, so that
 * the thread that allocated them frees them. Freeing memory that another thread allocated
 * takes the lock of that thread's allocator arena, which its own allocations contend for:
 * the daemon's HTTP threads released every reply its workers made (wrk -t2 -c32, distinct
 * 200-point bode requests: ~3.5 % more requests a second with the replies sent home). The
 * owner frees what came back whenever it calls srv_body_home_drain. Bodies of at most about
 * max_bytes in all (counted by length: their buffers may be larger) wait there; past that, a
 * release frees the body where it is. */
typedef struct srv_body_home {
    _Atomic(srv_body *) head; /* released bodies, linked through next */
    atomic_size_t bytes;      /* their lengths (approximately: a bound, not an account) */
    size_t max_bytes;
} srv_body_home;

/* An empty home that holds up to about max_bytes of released bodies. */
void srv_body_home_init(srv_body_home *h, size_t max_bytes);
/* Frees the bodies released to h. Only its owner calls it while bodies can still be
 * released; at the end, once no body can reach h, anyone may. */
void srv_body_home_drain(srv_body_home *h);

/* A body holding a copy of len bytes (NUL-terminated after them), with one reference held
 * by the caller. NULL when out of memory. */
srv_body *srv_body_copy(const void *bytes, size_t len);
/* A body that takes over a malloc'd buffer of len bytes followed by a NUL, with one reference
 * held by the caller; the buffer is freed with the body. NULL when out of memory: the buffer
 * then still belongs to the caller. */
srv_body *srv_body_adopt(char *bytes, size_t len);
/* srv_body_adopt whose last release hands the body to home (NULL: frees it there). */
srv_body *srv_body_adopt_at(char *bytes, size_t len, srv_body_home *home);
/* Takes another reference to b (not NULL). Returns b. */
srv_body *srv_body_ref(srv_body *b);
/* Drops one reference; the last frees the body. NULL is fine. */
void srv_body_release(srv_body *b);

#endif
