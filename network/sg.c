/* The SimGrid engine's plumbing on the library's side (built with
 * -Dsimgrid; no SimGrid header here): the module compsched-simgrid.so
 * loaded by name, the child process each use of SimGrid runs in (SimGrid
 * can be initialised once per process), and the check of the routes
 * against SimGrid's own clusters. */
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "net.h"

/* $CS_SIMGRID_MODULE, else where `meson install` puts it, else where the
 * build tree has it (for the programs run from there): the first of them
 * built with this library's interface (CS__SG_INTERFACE), so that a build
 * tree's programs pass over an older installed module. */
void *cs__sg_symbol(const char *name, struct cs_err *err)
{
	const char *env = getenv("CS_SIMGRID_MODULE");
	const char *const paths[] = {env && *env ? env : NULL, CS_SIMGRID_MODULE_INSTALLED,
	                             CS_SIMGRID_MODULE_BUILD};
	char why[512] = "not found";
	bool stale = false; /* the reason to give: a module of another build outranks a missing one */
	for (size_t i = 0; i < sizeof paths / sizeof *paths; i++) {
		if (!paths[i])
			continue;
		void *h = dlopen(paths[i], RTLD_NOW | RTLD_LOCAL);
		if (!h) {
			const char *e = dlerror();
			if (!stale)
				snprintf(why, sizeof why, "%s", e);
			continue;
		}
		cs__sg_interface_fn interface = NULL;
		*(void **)&interface = dlsym(h, "cs_simgrid_interface");
		const uint64_t got = interface ? interface() : 0;
		if (got != CS__SG_INTERFACE) {
			snprintf(why, sizeof why,
			         "%.300s: built for another compsched (interface %#llx, this library's %#llx); "
			         "CS_SIMGRID_MODULE names the one to load",
			         paths[i], (unsigned long long)got, (unsigned long long)CS__SG_INTERFACE);
			stale = true;
			dlclose(h);
			continue;
		}
		void *f = dlsym(h, name);
		if (f)
			return f;
		snprintf(why, sizeof why, "%.300s: a module without its entry", paths[i]);
	}
	cs__fail(err, CS_EDEPENDENCY, "--engine simgrid: cannot load compsched-simgrid.so (%s)", why);
	return NULL;
}

int cs__sg_spawn(int *fd, struct cs_err *err)
{
	int fds[2];
	if (pipe(fds) != 0) {
		cs__fail(err, CS_EIO, "SimGrid: cannot make a pipe: %s", strerror(errno));
		return -1;
	}
	fflush(NULL); /* nothing buffered is written twice */
	pid_t pid = fork();
	if (pid < 0) {
		close(fds[0]);
		close(fds[1]);
		cs__fail(err, CS_EIO, "SimGrid: cannot fork: %s", strerror(errno));
		return -1;
	}
	close(fds[pid == 0 ? 0 : 1]);
	*fd = fds[pid == 0 ? 1 : 0];
	return (int)pid;
}

enum cs_status cs__sg_reap(int pid, bool ok, struct cs_err *err)
{
	int wst = 0;
	while (waitpid((pid_t)pid, &wst, 0) < 0 && errno == EINTR)
		;
	if (ok)
		return CS_OK;
	return cs__fail(err, CS_EIO, "SimGrid: the simulation ended without a result (%s %d)",
	                WIFSIGNALED(wst) ? "signal" : "exit status",
	                WIFSIGNALED(wst) ? WTERMSIG(wst) : WEXITSTATUS(wst));
}

bool cs__pipe_all(int fd, void *buf, size_t len, bool out)
{
	char *p = buf;
	while (len) {
		ssize_t k = out ? write(fd, p, len) : read(fd, p, len);
		if (k < 0 && errno == EINTR)
			continue;
		if (k <= 0)
			return false;
		p += k;
		len -= (size_t)k;
	}
	return true;
}

/* The route check's answer through the pipe, written (out) or read. */
static bool routes_io(int fd, enum cs_status *st, struct cs_err *e, int32_t *hops, int64_t *path,
                      size_t np, int maxhops, bool out)
{
	return cs__pipe_all(fd, st, sizeof *st, out) && cs__pipe_all(fd, e, sizeof *e, out) &&
	       (*st != CS_OK ||
	        (cs__pipe_all(fd, hops, np * sizeof *hops, out) &&
	         (!path || cs__pipe_all(fd, path, np * (size_t)maxhops * sizeof *path, out))));
}

/* SimGrid's clusters against network/topology.c: a torus of the same
 * dimensions (SimGrid numbers its nodes x fastest, as we do), a fat tree
 * of the same arity and levels (SimGrid's "levels;down;up;parallel": K
 * down at every level, 1 up from a node and K up from a switch). */
enum cs_status cs__sg_cluster_routes(const cs_platform *p, int64_t nnodes, int maxhops,
                                     int32_t *hops, int64_t *path, struct cs_err *err)
{
	char params[256];
	const char *topo;
	if (p->topo == CS_TOPO_TORUS) {
		topo = "TORUS";
		snprintf(params, sizeof params, "%d,%d,%d", (int)p->torus[0], (int)p->torus[1],
		         (int)p->torus[2]);
	} else if (p->topo == CS_TOPO_FAT_TREE) {
		topo = "FAT_TREE";
		size_t len = (size_t)snprintf(params, sizeof params, "%d;", (int)p->ft_levels);
		for (int part = 0; part < 3; part++)
			for (int32_t l = 0; l < p->ft_levels && len < sizeof params; l++)
				len += (size_t)snprintf(params + len, sizeof params - len, "%d%s",
				                        part == 0 ? (int)p->ft_k : part == 1 ? (l ? (int)p->ft_k : 1) : 1,
				                        l + 1 < p->ft_levels ? "," : part < 2 ? ";" : "");
	} else {
		return cs__fail(err, CS_EINVAL, "SimGrid routes: only a torus or a fat tree");
	}
	cs__sg_routes_fn fn = NULL;
	*(void **)&fn = cs__sg_symbol("cs_simgrid_cluster_routes", err);
	if (!fn)
		return err->status;
	const size_t np = (size_t)nnodes * (size_t)nnodes;
	int fd;
	const int pid = cs__sg_spawn(&fd, err);
	if (pid == 0) {
		struct cs_err e = {0};
		enum cs_status st = fn(topo, params, nnodes, maxhops, hops, path, &e);
		const bool ok = routes_io(fd, &st, &e, hops, path, np, maxhops, true);
		close(fd);
		_exit(ok ? 0 : 1);
	}
	if (pid < 0)
		return err->status;
	enum cs_status st = CS_OK;
	struct cs_err e;
	const bool ok = routes_io(fd, &st, &e, hops, path, np, maxhops, false);
	close(fd);
	enum cs_status rs = cs__sg_reap(pid, ok, err);
	if (rs != CS_OK)
		return rs;
	if (st != CS_OK)
		return cs__fail(err, st, "%s", e.msg);
	return CS_OK;
}
