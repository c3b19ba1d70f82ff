/* The listening socket and its accepting thread (server/listen.c). Expected behaviour, from
 * server/listen.h: every connection made to the port reaches the callback once, as a
 * non-blocking, close-on-exec descriptor; after srv_listener_stop the port refuses
 * connections; an address that is not an IP address, or a port another socket listens on,
 * is refused at start with -EINVAL / -EADDRINUSE and a message naming the address. */
#include <arpa/inet.h>
#include <check.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <stdatomic.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "server/listen.h"

typedef struct seen {
    atomic_int count;
    atomic_int nonblocking;
    atomic_int cloexec;
    atomic_int inet;
} seen;

static void on_accept(void *user, int fd, const struct sockaddr *addr, socklen_t len)
{
    seen *s = user;
    if ((fcntl(fd, F_GETFL) & O_NONBLOCK) != 0)
        atomic_fetch_add(&s->nonblocking, 1);
    if ((fcntl(fd, F_GETFD) & FD_CLOEXEC) != 0)
        atomic_fetch_add(&s->cloexec, 1);
    if (len == sizeof(struct sockaddr_in) && addr->sa_family == AF_INET)
        atomic_fetch_add(&s->inet, 1);
    close(fd);
    atomic_fetch_add(&s->count, 1);
}

static int connect_to(int family, int port)
{
    int fd = socket(family, SOCK_STREAM, 0);
    if (fd < 0)
        return -1;
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    socklen_t sl;
    if (family == AF_INET) {
        struct sockaddr_in *a = (struct sockaddr_in *)&ss;
        a->sin_family = AF_INET;
        a->sin_port = htons((uint16_t)port);
        a->sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        sl = sizeof *a;
    } else {
        struct sockaddr_in6 *a = (struct sockaddr_in6 *)&ss;
        a->sin6_family = AF_INET6;
        a->sin6_port = htons((uint16_t)port);
        a->sin6_addr = in6addr_loopback;
        sl = sizeof *a;
    }
    if (connect(fd, (struct sockaddr *)&ss, sl) != 0) {
        int e = errno;
        close(fd);
        errno = e;
        return -1;
    }
    return fd;
}

static void wait_count(seen *s, int n)
{
    for (int i = 0; i < 500 && atomic_load(&s->count) < n; i++) {
        struct timespec ts = {0, 10 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
}

START_TEST(test_accepts_every_connection_then_refuses)
{
    seen s = {0};
    srv_listener *l = NULL;
    char err[256];
    ck_assert_int_eq(srv_listener_start("127.0.0.1", 0, on_accept, &s, &l, err, sizeof err), 0);
    int port = srv_listener_port(l);
    ck_assert_int_gt(port, 0);
    enum { N = 40 };
    int fds[N];
    for (int i = 0; i < N; i++) {
        fds[i] = connect_to(AF_INET, port);
        ck_assert_int_ge(fds[i], 0);
    }
    wait_count(&s, N);
    ck_assert_int_eq(atomic_load(&s.count), N);
    ck_assert_int_eq(atomic_load(&s.nonblocking), N);
    ck_assert_int_eq(atomic_load(&s.cloexec), N);
    ck_assert_int_eq(atomic_load(&s.inet), N);
    for (int i = 0; i < N; i++)
        close(fds[i]);
    srv_listener_stop(l);
    srv_listener_stop(l);   /* idempotent */
    errno = 0;
    ck_assert_int_lt(connect_to(AF_INET, port), 0);
    ck_assert_int_eq(errno, ECONNREFUSED);
    srv_listener_free(l);
    srv_listener_free(NULL);
}
END_TEST

START_TEST(test_refusals_at_start)
{
    seen s = {0};
    srv_listener *l = NULL, *other = NULL;
    char err[256];
    ck_assert_int_eq(srv_listener_start("300.1.2.3", 0, on_accept, &s, &l, err, sizeof err),
                     -EINVAL);
    ck_assert_ptr_null(l);
    ck_assert_msg(strstr(err, "300.1.2.3") != NULL && strstr(err, "not an IP address") != NULL,
                  "%s", err);
    ck_assert_int_eq(srv_listener_start("127.0.0.1", 0, on_accept, &s, &l, err, sizeof err), 0);
    int port = srv_listener_port(l);
    ck_assert_int_eq(srv_listener_start("127.0.0.1", port, on_accept, &s, &other, err,
                                        sizeof err), -EADDRINUSE);
    ck_assert_ptr_null(other);
    ck_assert_msg(strstr(err, "in use") != NULL, "%s", err);
    srv_listener_free(l);
}
END_TEST

START_TEST(test_ipv6_loopback)
{
    int probe = socket(AF_INET6, SOCK_STREAM, 0);
    if (probe < 0)
        return;   /* no IPv6 on this machine: nothing to check */
    close(probe);
    seen s = {0};
    srv_listener *l = NULL;
    char err[256];
    int rc = srv_listener_start("::1", 0, on_accept, &s, &l, err, sizeof err);
    if (rc == -EADDRNOTAVAIL)
        return;   /* IPv6 sockets but no ::1 configured */
    ck_assert_msg(rc == 0, "%s", err);
    int fd = connect_to(AF_INET6, srv_listener_port(l));
    ck_assert_int_ge(fd, 0);
    wait_count(&s, 1);
    ck_assert_int_eq(atomic_load(&s.count), 1);
    ck_assert_int_eq(atomic_load(&s.inet), 0);   /* an IPv6 peer */
    close(fd);
    srv_listener_free(l);
}
END_TEST

static Suite *listen_suite(void)
{
    Suite *s = suite_create("listen");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_accepts_every_connection_then_refuses);
    tcase_add_test(tc, test_refusals_at_start);
    tcase_add_test(tc, test_ipv6_loopback);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(listen_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
