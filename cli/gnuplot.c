/* gnuplot as a child process, for the plots of reproduce, compare and
 * --gantt. */
#include <fcntl.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <compsched/status.h>

#include "cli.h"
#include "output.h"

extern char **environ;

int run_gnuplot(const char *script, bool *missing)
{
	pid_t pid;
	char *argv[] = {"gnuplot", (char *)script, NULL};
	posix_spawn_file_actions_t fa;
	posix_spawn_file_actions_init(&fa);
	posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
	int rc = posix_spawnp(&pid, "gnuplot", &fa, NULL, argv, environ);
	posix_spawn_file_actions_destroy(&fa);
	if (rc != 0) {
		*missing = true;
		return 0;
	}
	int st;
	if (waitpid(pid, &st, 0) != pid || !WIFEXITED(st) || WEXITSTATUS(st) != 0)
		return fail("gnuplot failed on %s", script);
	return 0;
}


int opt_plot_file(const char *option, const char *file, struct cs_err *e)
{
	const char *ext = strrchr(file, '.');
	e->status = CS_EINVAL;
	if (!ext || (strcmp(ext, ".svg") != 0 && strcmp(ext, ".png") != 0))
		snprintf(e->msg, sizeof e->msg, "%s: '%s' must end in .png or .svg", option, file);
	else if (strchr(file, '\'') || strchr(file, '\n'))
		snprintf(e->msg, sizeof e->msg,
		         "%s: '%s': a file name with quotes or newlines cannot go to gnuplot", option, file);
	else
		return 0;
	return 2;
}

int plot_open(struct plot *p, const char *file)
{
	*p = (struct plot){.svg = strcmp(strrchr(file, '.'), ".svg") == 0};
	snprintf(p->dir, sizeof p->dir, "/tmp/compsched-plot-XXXXXX");
	if (!mkdtemp(p->dir)) {
		p->dir[0] = 0;
		return write_failed("/tmp/compsched-plot-XXXXXX");
	}
	snprintf(p->data, sizeof p->data, "%s/data.tsv", p->dir);
	snprintf(p->script, sizeof p->script, "%s/plot.gp", p->dir);
	p->d = fopen(p->data, "w");
	p->g = fopen(p->script, "w");
	if (!p->d || !p->g)
		return plot_finish(p, write_failed(p->d ? p->script : p->data), NULL);
	if (!output_open(&p->img, file))
		return plot_finish(p, write_failed(file), NULL);
	if (p->img.direct) /* gnuplot writes a file of its own, then renamed */
		return plot_finish(p, fail("%s: a picture goes to a file, not a device", file), NULL);
	return 0;
}

int plot_finish(struct plot *p, int rc, const char *option)
{
	if (rc == 0 && (fclose(p->d) != 0 || fclose(p->g) != 0))
		rc = write_failed(p->data);
	else if (rc == 0)
		p->d = p->g = NULL;
	bool missing = false;
	if (rc == 0 && (rc = run_gnuplot(p->script, &missing)) == 0 && missing)
		rc = fail("%s needs gnuplot (apt-get install gnuplot-nox)", option);
	if (rc == 0 && !output_commit(&p->img))
		rc = write_failed(p->img.path);
	if (rc && p->img.f)
		output_abort(&p->img);
	if (p->d)
		fclose(p->d);
	if (p->g)
		fclose(p->g);
	if (p->dir[0]) {
		unlink(p->data);
		unlink(p->script);
		rmdir(p->dir);
	}
	return rc;
}
