/* The ltid program's life: flags and environment, signals, start, wait, graceful stop. */
#include "server/daemon.h"

#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server/config.h"
#include "server/log.h"
#include "server/server.h"

static const char *env_lookup(const char *name)
{
    return getenv(name);
}

int srv_daemon_main(int argc, char **argv)
{
    srv_config cfg;
    char err[512];
    srv_config_default(&cfg);
    int rc = srv_config_parse(&cfg, argc, argv, env_lookup, stdout, err, sizeof err);
    if (rc == 1)
        return 0;
    if (rc != 0) {
        fprintf(stderr, "ltid: %s\n", err);
        return 2;
    }
    srv_log_set_level(cfg.log_level);

    /* Block the stop signals in every thread (they inherit the mask); this one waits for
     * them with sigwait. SIGPIPE is ignored: a vanished client is an error return. */
    sigset_t stop;
    sigemptyset(&stop);
    sigaddset(&stop, SIGTERM);
    sigaddset(&stop, SIGINT);
    pthread_sigmask(SIG_BLOCK, &stop, NULL);
    signal(SIGPIPE, SIG_IGN);

    srv_server *srv = NULL;
    if (srv_server_start(&cfg, &srv, err, sizeof err) != 0) {
        fprintf(stderr, "ltid: %s\n", err);
        return 1;
    }
    const char *host = cfg.bind;
    int v6 = strchr(host, ':') != NULL;
    fprintf(stderr, "ltid listening on http://%s%s%s:%d\n", v6 ? "[" : "", host, v6 ? "]" : "",
            srv_server_port(srv));
    fflush(stderr);

    int sig = 0;
    while (sigwait(&stop, &sig) != 0) {
    }
    srv_log(SRV_LOG_INFO, "signal %d: stopping (grace %d s)", sig, cfg.shutdown_grace_s);
    srv_server_free(srv);
    srv_log(SRV_LOG_INFO, "stopped");
    return 0;
}
