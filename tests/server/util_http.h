/* Test support: a tiny HTTP/1.1 client over sockets, and starting/stopping the real ltid.
 * Each request opens a connection and sends "Connection: close". */
#ifndef LTI_TESTS_SERVER_UTIL_HTTP_H
#define LTI_TESTS_SERVER_UTIL_HTTP_H

#include <check.h>
#include <stddef.h>
#include <sys/types.h>

typedef struct http_resp {
    int status;          /* -1 when the exchange failed */
    char *head;          /* the header block, NUL-terminated */
    char *body;          /* NUL-terminated after len bytes */
    size_t len;
} http_resp;

/* Sends one request to 127.0.0.1:port. extra holds additional header lines, each ending in
 * "\r\n" (may be NULL). With chunk > 0 the body goes chunked in pieces of that size.
 * Returns 0 with *out filled (caller http_resp_free's it), or -1. */
int http_request(int port, const char *method, const char *path, const char *extra,
                 const void *body, size_t len, size_t chunk, http_resp *out);
/* POST with Content-Type: application/json. */
int http_post_json(int port, const char *path, const char *extra, const char *json,
                   http_resp *out);
int http_get(int port, const char *path, const char *extra, http_resp *out);

/* http_get / http_post_json that fail the running test unless the exchange worked and the
 * answer has the given status (the response is freed here). */
void http_get_expect(int port, const char *path, const char *extra, int status);
void http_post_expect(int port, const char *path, const char *extra, const char *json,
                      int status);

/* The value of a response header (case-insensitive name) copied into buf, or NULL. */
const char *http_header(const http_resp *r, const char *name, char *buf, size_t bufsz);
void http_resp_free(http_resp *r);

typedef struct ltid_proc {
    pid_t pid;
    int port;
    char log_path[512];
} ltid_proc;

/* Starts $LTI_BUILD/ltid --port 0 --db db plus args (NULL-terminated, may be NULL) with
 * stderr into log_path, and waits (up to 30 s) for its "ltid listening on" line. Returns 0,
 * or the exit status it died with when it did not come up (then p->pid is 0), or -1. */
int ltid_start(ltid_proc *p, const char *db, const char *log_path, const char *const *args);
/* Sends sig and waits (up to 60 s) for the exit. Returns the exit status, 128 + signal when
 * killed by one, or -1 on a timeout (then it is killed). */
int ltid_stop(ltid_proc *p, int sig);
/* Reads the log file (malloc'd, caller frees). */
char *ltid_log(const ltid_proc *p);

/* The main() of a suite that drives the real daemon: when $LTI_BUILD/ltid is not built yet,
 * prints that name is skipped and returns 77 (CTest's SKIP_RETURN_CODE); otherwise runs every
 * test of s (CK_NORMAL) and returns 0 when all passed, else 1. Takes s over (freed here). */
int ltid_suite_main(const char *name, Suite *s);

/* A slow analysis: lsim of a 150-state chain over 1,999,001 samples (under the default
 * max_points of 2,000,000), about 150^2 * 2e6 = 4.5e10 multiply-adds, tens of seconds: long
 * enough to be cancelled, killed or timed out. Returns the JSON request (malloc'd, caller
 * frees); fails the running test when out of memory. */
char *slow_request(void);
/* The same chain's lsim with "t": {"stop": stop, "dt": 0.001}: stop / 0.001 + 1 samples,
 * 150^2 multiply-adds each. */
char *chain_lsim_request(const char *stop);

/* Sleeps ms milliseconds. */
void msleep(int ms);

#endif
