#!/usr/bin/env python3
"""The manual pages, written from the programs' own --help (and, for the
platform's text form, `compsched platform --fields`) at build time, so that
a page cannot say what the program does not (docs/man/meson.build).

    manpage.py compsched     PROGRAM VERSION OUT   compsched(1)
    manpage.py compsched-mpi PROGRAM VERSION OUT   compsched-mpi(1)
    manpage.py platform      PROGRAM VERSION OUT   compsched-platform(5)

The help's layout is read as its authors write it: "usage:" and the lines
aligned under it are the synopsis; unindented lines are prose (a paragraph
until an indented line or a line ending in ':' that heads what follows);
an indented line starting with '-' is an option, the text after its first
run of two spaces its description, and the lines indented further below it
the rest of the description; other indented lines are kept as they are.
"""
import re
import subprocess
import sys

OPTION = re.compile(r"^(\s{1,8})(-\S.*?)(?:\s{2,}(\S.*))?$")


def esc(text):
    """Text for roff: backslashes as \\e, a leading period or quote
    guarded, hyphens of options and words kept as the minus they are."""
    text = text.replace("\\", "\\e").replace("-", "\\-")
    return "\\&" + text if text[:1] in (".", "'") else text


def help_of(*argv):
    p = subprocess.run(argv, capture_output=True, text=True, check=True)
    return p.stdout


def synopsis_and_body(text):
    lines = text.rstrip("\n").split("\n")
    assert lines[0].startswith("usage: "), f"{lines[0]!r} is not a usage line"
    usage = [lines[0][len("usage: "):]]
    i = 1
    # the lines aligned under the first (indented past an option's column)
    while i < len(lines) and re.match(r"^\s{6,}\S", lines[i]) and not OPTION.match(lines[i]):
        usage.append(lines[i].strip())
        i += 1
    return usage, lines[i:]


def body_to_roff(lines):
    out = []
    para = []
    entry = None  # an option: [spec, description words]

    def flush():
        nonlocal para, entry
        if para:
            out.append(".PP")
            out.append(esc(" ".join(para)))
            para = []
        if entry:
            out.append(".TP")
            out.append(".B " + esc(entry[0]))
            out.append(esc(" ".join(entry[1])) if entry[1] else "\\&")
            entry = None

    for i, line in enumerate(lines):
        if not line.strip():
            flush()
            continue
        m = OPTION.match(line)
        if not line[0].isspace():
            following = lines[i + 1] if i + 1 < len(lines) else ""
            heading = line.rstrip().endswith(":") and following[:1].isspace()
            if entry or heading:
                flush()
            para.append(line.strip())
            if heading:
                flush()
        elif m and len(m.group(1)) <= 8:
            flush()
            entry = [m.group(2).strip(), [m.group(3).strip()] if m.group(3) else []]
        elif entry:
            entry[1].append(line.strip())
        else:
            flush()
            out.append(".nf")
            out.append(esc(line.rstrip()))
            out.append(".fi")
    flush()
    return out


def header(name, section, version, summary):
    return [f'.TH {name.upper()} {section} "" "compsched {version}" "compsched"',
            ".SH NAME", f"{esc(name)} \\- {esc(summary)}"]


def synopsis(usage):
    out = [".SH SYNOPSIS", ".nf"]
    out += [esc(u) for u in usage]
    out.append(".fi")
    return out


EXIT = [".SH EXIT STATUS",
        "0 on success; 2 on bad input (an option, a file, a schedule or a platform "
        "that is wrong), with one line on standard error naming the problem and "
        "nothing written under the output's name; 1 when the machine ran out of memory."]


def compsched_page(prog, version):
    main = help_of(prog, "--help")
    usage, body = synopsis_and_body(main)
    out = header("compsched", 1, version, body[0].rstrip("."))
    out += synopsis(usage)
    out += [".SH DESCRIPTION", esc(body[0])]
    commands = []
    for line in body[1:]:
        m = re.match(r"^\s{2}(\S+)\s{2,}(\S.*)$", line)
        if m:
            commands.append((m.group(1), m.group(2)))
    out.append(".SH COMMANDS")
    for name, summary in commands:
        out += [".TP", f".B compsched {esc(name)}", esc(summary)]
    for name, _ in commands:
        u, b = synopsis_and_body(help_of(prog, name, "--help"))
        out += [f'.SH "COMPSCHED {esc(name.upper())}"', ".nf"]
        out += [esc(x) for x in u]
        out.append(".fi")
        out += body_to_roff(b)
    out += EXIT
    out += [".SH SEE ALSO", "compsched\\-mpi(1), compsched\\-platform(5); the README and docs/ of "
            "the source tree."]
    return out


def mpi_page(prog, version):
    usage, body = synopsis_and_body(help_of(prog, "--help"))
    out = header("compsched-mpi", 1, version,
                 "execute a compositing schedule on the ranks of an MPI job")
    out += synopsis(usage)
    out += [".SH DESCRIPTION"] + body_to_roff(body)
    out += EXIT
    out += [".SH ENVIRONMENT", "Started by mpirun (Open MPI); every rank parses the same "
            "arguments and rank 0 alone prints, for all ranks.",
            ".SH SEE ALSO", "compsched(1), compsched\\-platform(5), mpirun(1)."]
    return out


def platform_page(prog, version):
    usage, body = synopsis_and_body(help_of(prog, "platform", "--help"))
    out = header("compsched-platform", 5, version,
                 "the text form of a modeled machine for compsched time and -a auto")
    out += [".SH SYNOPSIS", ".nf", "compsched time ... \\-\\-platform FILE", ".fi"]
    out += [".SH DESCRIPTION", "A platform file describes the machine the network model of",
            ".B compsched time",
            "routes and times a schedule on: its topology, its NICs, links and cores and their "
            "rates, the MPI protocol's parameters.",
            ".B compsched platform NAME",
            "prints a preset in this form, every field written."]
    out += body_to_roff([b for b in body if not OPTION.match(b) and not b.startswith("   ")])
    out.append(".SH FIELDS")
    rows = help_of(prog, "platform", "--fields").rstrip("\n").split("\n")
    assert rows[0].split("\t") == ["field", "values", "default", "meaning"], rows[0]
    for row in rows[1:]:
        key, values, default, meaning = row.split("\t")
        tail = "required" if default == "required" else \
            default if default.startswith("required") else f"default {default}"
        out += [".TP", f".B {esc(key)}", esc(f"{meaning}. Takes {values}; {tail}.")]
    out.append(".SH PRESETS")
    for line in help_of(prog, "platform").rstrip("\n").split("\n"):
        name, summary = line.split(None, 1)
        out += [".TP", f".B {esc(name)}", esc(summary)]
    out += [".SH EXAMPLE", "The preset of the paper's machine, as a file would hold it:", ".PP",
            ".nf"]
    out += [esc(x) for x in help_of(prog, "platform", "xt4").rstrip("\n").split("\n")]
    out += [".fi", ".SH SEE ALSO", "compsched(1); docs/network.md of the source tree (the model, "
            "its routes and its sources)."]
    return out


def main():
    kind, prog, version, path = sys.argv[1:5]
    page = {"compsched": compsched_page, "compsched-mpi": mpi_page,
            "platform": platform_page}[kind](prog, version)
    with open(path, "w") as f:
        f.write("\n".join(page) + "\n")


if __name__ == "__main__":
    main()
