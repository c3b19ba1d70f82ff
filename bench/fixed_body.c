/* fixed_body: the HTTP ceiling for the benchmark. A libmicrohttpd server on 127.0.0.1 that
 * answers every request (any method, any path, its body read and discarded) with 200 and the
 * same JSON body of a given size, from one persistent response object. Same library and
 * threading model as ltid (epoll, internal thread pool, and, as ltid does, connections
 * accepted on a thread of their own and handed to the pool with MHD_add_connection, so that
 * they spread over its threads), no work per request: what the machine can do at best with
 * libmicrohttpd.
 *
 * Usage: fixed_body PORT BODY_BYTES [THREADS]   (THREADS defaults to the number of CPUs)
 * Prints "ready" on stdout once listening; stops on SIGINT or SIGTERM.
 * Built by bench/run: cc -O2 fixed_body.c $(pkg-config --cflags --libs libmicrohttpd). */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <errno.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

/* Marker stored in *req_cls after the first call for a request: its body is being read. */
static int reading_body;

static enum MHD_Result answer(void *cls, struct MHD_Connection *conn, const char *url,
                              const char *method, const char *version, const char *upload,
                              size_t *upload_size, void **req_cls)
{
    struct MHD_Response *resp = cls;

    (void)url;
    (void)method;
    (void)version;
    (void)upload;
    if (*req_cls == NULL) {
        *req_cls = &reading_body; /* headers only so far; body (if any) comes next */
        return MHD_YES;
    }
    if (*upload_size != 0) {
        *upload_size = 0; /* discard the body */
        return MHD_YES;
    }
    return MHD_queue_response(conn, MHD_HTTP_OK, resp);
}

/* The listening socket, accepted on by accept_main. */
static int fixed_body_listen_fd = -1;

/* Accepts until the listening socket is shut down, handing each connection to the pool. */
static void *accept_main(void *arg)
{
    struct MHD_Daemon *daemon = *(struct MHD_Daemon **)arg;

    for (;;) {
        struct sockaddr_storage ss;
        socklen_t sl = sizeof ss;
        int c = accept(fixed_body_listen_fd, (struct sockaddr *)&ss, &sl);

        if (c < 0) {
            if (errno == EINTR || errno == ECONNABORTED)
                continue;
            break; /* shut down (or out of descriptors: the run is spoilt anyway) */
        }
        MHD_add_connection(daemon, c, (struct sockaddr *)&ss, sl); /* closes c on failure */
    }
    return NULL;
}

/* Fills buf[0..len-1] with a valid JSON object of exactly len bytes (len >= 16). */
static void fill_body(char *buf, size_t len)
{
    static const char head[] = "{\"pad\":\"";
    size_t k;

    memcpy(buf, head, sizeof head - 1);
    for (k = sizeof head - 1; k + 2 < len; k++)
        buf[k] = (char)('a' + k % 26);
    buf[len - 2] = '"';
    buf[len - 1] = '}';
}

int main(int argc, char **argv)
{
    struct MHD_Daemon *daemon = NULL;
    struct MHD_Response *resp = NULL;
    pthread_t acceptor;
    struct sockaddr_in addr;
    sigset_t stop;
    char *body = NULL;
    long port, len, threads;
    int sig = 0;
    int rc = 1;

    if (argc < 3) {
        fprintf(stderr, "usage: %s PORT BODY_BYTES [THREADS]\n", argv[0]);
        return 2;
    }
    port = strtol(argv[1], NULL, 10);
    len = strtol(argv[2], NULL, 10);
    threads = argc > 3 ? strtol(argv[3], NULL, 10) : sysconf(_SC_NPROCESSORS_ONLN);
    if (port <= 0 || port > 65535 || len < 16 || len > (1L << 26) || threads < 1 || threads > 256) {
        fprintf(stderr, "fixed_body: bad arguments\n");
        return 2;
    }
    body = malloc((size_t)len);
    if (body == NULL)
        goto out;
    fill_body(body, (size_t)len);
    resp = MHD_create_response_from_buffer((size_t)len, body, MHD_RESPMEM_PERSISTENT);
    if (resp == NULL)
        goto free_body;
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");

    /* Block the stop signals before the threads start so that only sigwait sees them. */
    sigemptyset(&stop);
    sigaddset(&stop, SIGINT);
    sigaddset(&stop, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stop, NULL);

    memset(&addr, 0, sizeof addr);
    addr.sin_family = AF_INET;
    addr.sin_port = htons((unsigned short)port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    fixed_body_listen_fd = socket(AF_INET, SOCK_STREAM, 0);
    {
        int one = 1;
        if (fixed_body_listen_fd < 0 ||
            setsockopt(fixed_body_listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 ||
            bind(fixed_body_listen_fd, (struct sockaddr *)&addr, sizeof addr) != 0 ||
            listen(fixed_body_listen_fd, SOMAXCONN) != 0) {
            fprintf(stderr, "fixed_body: cannot listen on 127.0.0.1:%ld\n", port);
            goto free_resp;
        }
    }
    daemon = MHD_start_daemon(MHD_USE_EPOLL_INTERNAL_THREAD | MHD_USE_ERROR_LOG |
                                  MHD_USE_NO_LISTEN_SOCKET, 0,
                              NULL, NULL, answer, resp,
                              MHD_OPTION_THREAD_POOL_SIZE, (unsigned int)threads,
                              MHD_OPTION_CONNECTION_LIMIT, 4096u,
                              MHD_OPTION_CONNECTION_TIMEOUT, 30u,
                              MHD_OPTION_END);
    if (daemon == NULL) {
        fprintf(stderr, "fixed_body: cannot start libmicrohttpd\n");
        goto free_resp;
    }
    if (pthread_create(&acceptor, NULL, accept_main, &daemon) != 0) {
        fprintf(stderr, "fixed_body: cannot start the accepting thread\n");
        MHD_stop_daemon(daemon);
        goto free_resp;
    }
    printf("ready\n");
    fflush(stdout);
    sigwait(&stop, &sig);
    shutdown(fixed_body_listen_fd, SHUT_RDWR); /* wakes the blocked accept */
    pthread_join(acceptor, NULL);
    MHD_stop_daemon(daemon);
    rc = 0;
free_resp:
    if (fixed_body_listen_fd >= 0)
        close(fixed_body_listen_fd);
    MHD_destroy_response(resp);
free_body:
    free(body);
out:
    return rc;
}
