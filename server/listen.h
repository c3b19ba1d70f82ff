/* The daemon's listening socket and the thread that accepts on it.
 *
 * libmicrohttpd's thread pool lets every HTTP thread accept on one shared socket, and the
 * thread that wakes first takes every connection waiting: a client that opens its
 * connections at once (wrk's 32, a browser's 6) often lands on one thread while the others
 * idle (7 of 8 runs of wrk here). So ltid accepts itself, on one thread, and hands each
 * connection to libmicrohttpd (MHD_add_connection), which spreads them over its threads by
 * socket number. Only accepting happens here: a connection's requests never touch this
 * thread. */
#ifndef LTI_SERVER_LISTEN_H
#define LTI_SERVER_LISTEN_H

#include <stddef.h>
#include <sys/socket.h>

typedef struct srv_listener srv_listener;

/* Called on the accepting thread for every connection: fd is non-blocking and close-on-exec,
 * and belongs to the callee from then on. */
typedef void (*srv_accept_fn)(void *user, int fd, const struct sockaddr *addr, socklen_t len);

/* Listens on address addr_text (IPv4, or IPv6 when it holds a ':', IPv6 only) and port (0: a free
 * one), with SO_REUSEADDR, and starts accepting. Returns 0 with *out set, or a negative errno
 * with a message in err (the address, and why). */
int srv_listener_start(const char *addr_text, int port, srv_accept_fn fn, void *user,
                       srv_listener **out, char *err, size_t errsz);
/* The port listened on. */
int srv_listener_port(const srv_listener *l);
/* Stops accepting: joins the thread, closes the socket (new connections are refused from
 * then on). Connections handed out stay open. Idempotent. */
void srv_listener_stop(srv_listener *l);
/* Stops (if needed) and frees. NULL is fine. */
void srv_listener_free(srv_listener *l);

#endif
