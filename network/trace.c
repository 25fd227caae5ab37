/* A timing as a trace in the trace-event JSON format ("Trace Event Format",
 * the Chromium project's document; Perfetto's UI and chrome://tracing open
 * it).  Choices made here:
 *  - a process per rank (pid = rank, sorted by rank), four threads in it:
 *    the stage (entered to left), the sends (entered to the last send
 *    done), the receive wait (entered to the last receive in hand) and the
 *    blends (first record started to last record done, the busy seconds as
 *    an argument): the intervals of cs_rank_time, so a slice's duration is
 *    the --report figure it comes from.  Within a thread the stages follow
 *    one another (a rank enters stage i + 1 when it leaves stage i), so no
 *    slices of a thread overlap, which the viewers need;
 *  - a message is a flow arrow from its sender's send slice at its posting
 *    to its receiver's receive-wait slice when the receiver had it ("bp":
 *    "e": bound to the enclosing slice), its stage, ends, bytes and times as
 *    arguments;
 *  - one more process, "network", holds the model's counters: per stage,
 *    from its start, the busiest link's and NIC's utilisation, and an
 *    instant event naming them (a measured trace, cs_trace_write, has none);
 *  - a measured trace says each rank's clock offset against rank 0's and
 *    the half round trip bounding it in the metadata;
 *  - times in microseconds with three decimals (nanoseconds). */
#include <math.h>
#include <stdio.h>

#include "run.h"

static void ts(FILE *f, const char *key, double seconds)
{
	fprintf(f, ",\"%s\":%.3f", key, seconds * 1e6);
}

static void slice(FILE *f, int32_t pid, int tid, const char *name, const char *cat, int32_t stage,
                  double t0, double t1, double busy)
{
	fprintf(f, ",\n{\"ph\":\"X\",\"name\":");
	cs__json_string(f, name);
	fprintf(f, ",\"cat\":\"%s\",\"pid\":%d,\"tid\":%d", cat, (int)pid, tid);
	ts(f, "ts", t0);
	ts(f, "dur", t1 - t0);
	fprintf(f, ",\"args\":{\"stage\":%d", (int)stage);
	if (busy >= 0)
		ts(f, "busy_us", busy);
	fputs("}}", f);
}

static void meta(FILE *f, const char *what, int32_t pid, int tid, const char *name)
{
	fprintf(f, ",\n{\"ph\":\"M\",\"name\":\"%s\",\"pid\":%d", what, (int)pid);
	if (tid >= 0)
		fprintf(f, ",\"tid\":%d", tid);
	fputs(",\"args\":{\"name\":", f);
	cs__json_string(f, name);
	fputs("}}", f);
}

enum { T_STAGE = 1, T_SEND, T_RECV, T_BLEND };

/* The trace of tr; the model's per-stage loads (counters) when t is given. */
static enum cs_status write_trace(const struct cs_trace *tr, const cs_timing *t, FILE *f,
                                  struct cs_err *err)
{
	const int32_t n = tr->ranks;
	const int32_t stages = tr->stages;
	fputs("{\"displayTimeUnit\":\"ns\",\"otherData\":{\"title\":", f);
	cs__json_string(f, tr->title ? tr->title : "");
	fputs(",\"source\":", f);
	cs__json_string(f, tr->source ? tr->source : "");
	fputs(",\"makespan_s\":", f);
	cs__json_double(f, tr->makespan);
	fprintf(f, ",\"ranks\":%d,\"stages\":%d,\"messages\":%lld", (int)n, (int)stages,
	        (long long)tr->nmessages);
	if (tr->clock_offset) {
		/* each rank's clock against rank 0's, and the half round trip that
		 * bounds the estimate; the times here are on rank 0's clock */
		fputs(",\"clock_offset_s\":[", f);
		for (int32_t r = 0; r < n; r++) {
			fputs(r ? "," : "", f);
			cs__json_double(f, tr->clock_offset[r]);
		}
		fputs("],\"clock_error_s\":[", f);
		for (int32_t r = 0; r < n; r++) {
			fputs(r ? "," : "", f);
			cs__json_double(f, tr->clock_error ? tr->clock_error[r] : 0);
		}
		fputc(']', f);
		if (tr->clock_reference) {
			fputs(",\"clock_reference_s\":[", f);
			for (int32_t r = 0; r < n; r++) {
				fputs(r ? "," : "", f);
				cs__json_double(f, tr->clock_reference[r]);
			}
			fputc(']', f);
		}
	}
	fputs("},\n\"traceEvents\":[", f);
	/* the first event has no leading comma: a metadata event of the
	 * network process, which every trace has */
	fprintf(f, "\n{\"ph\":\"M\",\"name\":\"process_name\",\"pid\":%d,"
	           "\"args\":{\"name\":\"network\"}}", (int)n);
	fprintf(f, ",\n{\"ph\":\"M\",\"name\":\"process_sort_index\",\"pid\":%d,"
	           "\"args\":{\"sort_index\":%d}}", (int)n, (int)n);
	char name[64];
	for (int32_t r = 0; r < n; r++) {
		snprintf(name, sizeof name, "rank %d", (int)r);
		meta(f, "process_name", r, -1, name);
		fprintf(f, ",\n{\"ph\":\"M\",\"name\":\"process_sort_index\",\"pid\":%d,"
		           "\"args\":{\"sort_index\":%d}}", (int)r, (int)r);
		meta(f, "thread_name", r, T_STAGE, "stage");
		meta(f, "thread_name", r, T_SEND, "send");
		meta(f, "thread_name", r, T_RECV, "receive wait");
		meta(f, "thread_name", r, T_BLEND, "blend");
	}
	for (int32_t st = 1; st <= stages; st++) {
		const struct cs_rank_time *x = tr->times + (size_t)(st - 1) * (size_t)n;
		/* the gather, when timed, is the stage after the schedule's last */
		if (tr->gather && st == stages)
			snprintf(name, sizeof name, "gather");
		else
			snprintf(name, sizeof name, "stage %d", (int)st);
		for (int32_t r = 0; r < n; r++) {
			slice(f, r, T_STAGE, name, "stage", st, x[r].start, x[r].end, -1);
			slice(f, r, T_SEND, "send", "send", st, x[r].start, x[r].send_end, -1);
			slice(f, r, T_RECV, "receive wait", "receive", st, x[r].start, x[r].recv_end, -1);
			slice(f, r, T_BLEND, "blend", "blend", st, x[r].blend_start, x[r].blend_end,
			      x[r].blend_busy);
		}
		if (!t)
			continue;
		const struct cs_stage_time *y = cs_timing_stage(t, st);
		char ln[128], nn[64];
		cs_timing_resource_name(t, y->link.id, ln, sizeof ln);
		cs_timing_resource_name(t, y->nic.id, nn, sizeof nn);
		fprintf(f, ",\n{\"ph\":\"C\",\"name\":\"busiest link utilisation\",\"pid\":%d", (int)n);
		ts(f, "ts", y->start);
		fprintf(f, ",\"args\":{\"utilisation\":%.6g}}", y->link.utilisation);
		fprintf(f, ",\n{\"ph\":\"C\",\"name\":\"busiest NIC utilisation\",\"pid\":%d", (int)n);
		ts(f, "ts", y->start);
		fprintf(f, ",\"args\":{\"utilisation\":%.6g}}", y->nic.utilisation);
		fprintf(f, ",\n{\"ph\":\"i\",\"s\":\"p\",\"name\":");
		cs__json_string(f, name);
		fprintf(f, ",\"pid\":%d,\"tid\":0", (int)n);
		ts(f, "ts", y->start);
		fprintf(f, ",\"args\":{\"stage\":%d,\"busiest_link\":", (int)st);
		cs__json_string(f, ln);
		fprintf(f, ",\"link_bytes\":%.17g,\"link_utilisation\":%.6g,\"busiest_nic\":",
		        y->link.bytes, y->link.utilisation);
		cs__json_string(f, nn);
		fprintf(f, ",\"nic_bytes\":%.17g,\"nic_utilisation\":%.6g}}", y->nic.bytes,
		        y->nic.utilisation);
	}
	if (t && stages > 0) {
		/* the counters fall to zero when the last rank is done */
		for (int k = 0; k < 2; k++) {
			fprintf(f, ",\n{\"ph\":\"C\",\"name\":\"busiest %s utilisation\",\"pid\":%d",
			        k ? "NIC" : "link", (int)n);
			ts(f, "ts", tr->makespan);
			fputs(",\"args\":{\"utilisation\":0}}", f);
		}
	}
	for (int64_t i = 0; i < tr->nmessages; i++) {
		const struct cs_message_time *m = &tr->messages[i];
		fprintf(f, ",\n{\"ph\":\"s\",\"name\":\"message\",\"cat\":\"message\",\"id\":%lld,"
		           "\"pid\":%d,\"tid\":%d", (long long)i, (int)m->src, T_SEND);
		ts(f, "ts", m->posted);
		fprintf(f, ",\"args\":{\"stage\":%d,\"src\":%d,\"dst\":%d,\"bytes\":%.17g", (int)m->stage,
		        (int)m->src, (int)m->dst, m->bytes);
		ts(f, "start_us", m->start);
		ts(f, "end_us", m->end);
		fputs("}}", f);
		fprintf(f, ",\n{\"ph\":\"f\",\"bp\":\"e\",\"name\":\"message\",\"cat\":\"message\","
		           "\"id\":%lld,\"pid\":%d,\"tid\":%d", (long long)i, (int)m->dst, T_RECV);
		ts(f, "ts", m->usable);
		fputs("}", f);
	}
	fputs("\n]}\n", f);
	if (ferror(f))
		return cs__fail(err, CS_EIO, "cannot write the trace");
	return CS_OK;
}

enum cs_status cs_trace_write(const struct cs_trace *tr, FILE *f, struct cs_err *err)
{
	if (tr->ranks < 0 || tr->stages < 0 || (tr->ranks && tr->stages && !tr->times) ||
	    tr->nmessages < 0 || (tr->nmessages && !tr->messages))
		return cs__fail(err, CS_EINVAL, "trace: %d ranks, %d stages, %lld messages without "
		                "their records", (int)tr->ranks, (int)tr->stages,
		                (long long)tr->nmessages);
	for (int64_t i = 0; i < tr->nmessages; i++) {
		const struct cs_message_time *m = &tr->messages[i];
		if (m->src < 0 || m->src >= tr->ranks || m->dst < 0 || m->dst >= tr->ranks ||
		    m->stage < 1 || m->stage > tr->stages)
			return cs__fail(err, CS_EINVAL, "trace: message %lld: %d -> %d at stage %d, "
			                "outside %d ranks and %d stages", (long long)i, (int)m->src,
			                (int)m->dst, (int)m->stage, (int)tr->ranks, (int)tr->stages);
	}
	return write_trace(tr, NULL, f, err);
}

enum cs_status cs_timing_write_trace(const cs_timing *t, const char *title, FILE *f,
                                     struct cs_err *err)
{
	const struct cs_trace tr = {.title = title,
	                            .source = "compsched time: the network model's timing",
	                            .ranks = t->nranks,
	                            .stages = t->nstages,
	                            .gather = t->gather,
	                            .times = t->ranks,
	                            .messages = t->msgs,
	                            .nmessages = t->nmsgs,
	                            .makespan = t->makespan};
	return write_trace(&tr, t, f, err);
}
