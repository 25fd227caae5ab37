#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "output.h"

bool output_open(struct output *o, const char *path)
{
	o->f = NULL;
	o->path = o->tmp = NULL;
	o->direct = false;
	if (!path || strcmp(path, "-") == 0) {
		o->f = stdout;
		return true;
	}
	/* A device, a FIFO or a socket (-o /dev/null) is written as it is: a
	 * temporary renamed over it would replace the device with a file (as
	 * root, /dev/null itself), and "whole or not at all" means nothing
	 * for a stream. */
	struct stat st;
	if (stat(path, &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
		o->f = fopen(path, "w");
		o->direct = o->f != NULL;
		return o->f != NULL;
	}
	size_t len = strlen(path);
	o->path = malloc(len + 1);
	o->tmp = malloc(len + 16);
	if (!o->path || !o->tmp) {
		free(o->path);
		free(o->tmp);
		errno = ENOMEM;
		return false;
	}
	memcpy(o->path, path, len + 1);
	snprintf(o->tmp, len + 16, "%s.tmp.XXXXXX", path);
	int fd = mkstemp(o->tmp);
	/* mkstemp makes the file 0600; give it the mode a plain fopen would */
	mode_t mask = umask(0);
	umask(mask);
	if (fd < 0 || fchmod(fd, 0666 & ~mask) != 0 || !(o->f = fdopen(fd, "w"))) {
		int e = errno;
		if (fd >= 0) {
			close(fd);
			unlink(o->tmp);
		}
		free(o->path);
		free(o->tmp);
		o->path = o->tmp = NULL;
		errno = e;
		return false;
	}
	return true;
}

bool output_commit(struct output *o)
{
	if (o->direct) {
		bool ok = fflush(o->f) == 0 && !ferror(o->f);
		ok = fclose(o->f) == 0 && ok;
		o->f = NULL;
		o->direct = false;
		return ok;
	}
	if (!o->path)
		return fflush(o->f) == 0 && !ferror(o->f);
	bool ok = fflush(o->f) == 0 && !ferror(o->f);
	int e = errno;
	if (fclose(o->f) != 0 && ok) {
		ok = false;
		e = errno;
	}
	o->f = NULL;
	if (ok && rename(o->tmp, o->path) != 0) {
		ok = false;
		e = errno;
	}
	if (!ok)
		unlink(o->tmp);
	free(o->path);
	free(o->tmp);
	o->path = o->tmp = NULL;
	errno = e;
	return ok;
}

bool output_probe(const char *path)
{
	struct output o;
	if (!output_open(&o, path))
		return false;
	output_abort(&o);
	return true;
}

void output_abort(struct output *o)
{
	if (o->direct) {
		fclose(o->f);
		o->f = NULL;
		o->direct = false;
		return;
	}
	if (!o->path)
		return;
	if (o->f)
		fclose(o->f);
	unlink(o->tmp);
	free(o->path);
	free(o->tmp);
	o->f = NULL;
	o->path = o->tmp = NULL;
}
