/* Test support for the robustness suites (test_access, test_faults, test_load, test_input):
 * raw sockets to the daemon, its resident memory and CPU time, a keep-alive HTTP/1.1 client. */
#ifndef LTI_TESTS_SERVER_UTIL_ROBUST_H
#define LTI_TESTS_SERVER_UTIL_ROBUST_H

#include <stddef.h>
#include <sys/types.h>

/* A TCP connection to 127.0.0.1:port with a receive timeout of timeout_ms, or -1. */
int rb_connect(int port, int timeout_ms);
/* VmRSS of pid in KiB (from /proc/PID/status), or -1. */
long rb_rss_kib(pid_t pid);
/* CPU seconds pid has used so far, user and system, all its threads (from /proc/PID/stat, in
 * clock ticks: 10 ms steps on Linux), or -1. Unlike the time an answer takes, it does not
 * grow with what else the machine is running. */
double rb_cpu_s(pid_t pid);
/* Monotonic seconds. */
double rb_now(void);

/* One keep-alive exchange on fd: sends method path with body (may be NULL) and extra header
 * lines ("Name: value\r\n"...), reads one response (Content-Length or chunked bodies are
 * not needed: the daemon always sends Content-Length). Returns the status, or -1 on a socket
 * error, a timeout or a malformed response; *closed is set when the server said
 * Connection: close. The body (malloc'd, NUL-terminated) goes to *body when not NULL. */
int rb_exchange(int fd, const char *method, const char *path, const char *extra,
                const char *body, size_t len, int *closed, char **body_out, char *head,
                size_t headsz);

/* Connections waiting in the accept queue of the socket listening on 127.0.0.1:port (read
 * from /proc/net/tcp), or -1 when there is none. */
int rb_accept_queue(int port);

/* Whether 127.0.0.1:port is listened on only on the loopback address, read from
 * /proc/net/tcp and /proc/net/tcp6: 1 loopback only, 0 some other address, -1 not found. */
int rb_listens_loopback_only(int port);

#endif
