#!/usr/bin/env python3
"""Runs the command blocks of README.md and docs/*.md against a build.

The documents stay the single source: this reads their ```sh and ```console
blocks and runs them, so a page that drifts from the tools fails the suite.

  ```sh       each line (with its backslash continuations and here-documents)
              is run by bash in order; the block fails on the first non-zero
              exit status. Nothing printed is compared.
  ```python   run whole by python3, with the Python client
              (services/clients/python) on its path; it must exit 0.
  ```console  a transcript: "$ COMMAND" lines, each followed by the output the
              page shows for it. The output must match, line for line, with
              dates and clock times masked; "..." inside a line matches any
              text, and a line that is only "..." any number of lines. A
              command that must fail shows its exit status as "[N]" on the
              line after its output.

A comment on the line before a block's fence changes how it is run:

  <!-- doc-test: skip: REASON -->  not run; --list prints every such block
  <!-- doc-test: silent -->        each command must print nothing (grep's
                                   exit status 1 for "nothing found" is fine)
  <!-- doc-test: daemon -->        a simulated omegad (config/sim.toml) runs
                                   for the block; OMEGAD_SOCKET names it
  <!-- doc-test: stop-after N -->  a command still running after N seconds
                                   gets SIGINT, as Ctrl-C would, and must
                                   then exit with status 0 (or 130, the
                                   shell's status for a Ctrl-C)
  <!-- doc-test: numbers R -->     numbers in a transcript's output may differ
                                   from the page's by the fraction R (0.02:
                                   2 %) or by one unit of the page's last digit
  <!-- doc-test: file NAME -->     any block: its text is written to NAME, for
                                   the blocks after it (a CSV, a TOML file)

Each document runs in its own scratch directory, which links build/, config/,
packaging/ and the other top-level directories of the source tree, so the
pages' paths work and nothing they create lands in the tree. build/services is
first on PATH, so a bare `omegad` or `omegactl` is the build's.

Usage: run_doc_blocks.py SOURCE_DIR BUILD_DIR [--list] [DOC ...]
"""

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

FENCE = re.compile(r"^```(\w*)\s*$")
DIRECTIVE = re.compile(r"^<!--\s*doc-test:\s*(.*?)\s*-->\s*$")
DATE_TIME = re.compile(
    r"\d{4}-\d{2}-\d{2}([T ]\d{2}:\d{2}(:\d{2}(\.\d+)?)?Z?)?|\b\d{2}:\d{2}:\d{2}(\.\d+)?\b")
NUMBER = re.compile(r"-?\d+(?:\.\d+)?")
COMMAND_TIMEOUT_S = 120
TOP_LEVEL = ["build", "config", "packaging", "src", "include", "drivers", "services", "tests",
             "bench", "docs", "CMakeLists.txt", "README.md"]


class Block:
    def __init__(self, doc, line, lang, text, directives):
        self.doc, self.line, self.lang, self.text = doc, line, lang, text
        self.directives = directives

    def where(self):
        return f"{self.doc}:{self.line}"

    def option(self, name):
        return self.directives.get(name)


def parse_directives(text):
    found = {}
    # A reason may hold semicolons: "skip:" takes the rest of the comment.
    head, marker, reason = text.partition("skip:")
    if marker:
        found["skip"] = reason.strip()
    for part in head.split(";"):
        part = part.strip()
        if not part:
            continue
        name, _, value = part.partition(" ")
        name = name.rstrip(":")
        found[name] = value.strip()
    return found


def read_blocks(source, doc):
    blocks = []
    with open(os.path.join(source, doc), encoding="utf-8") as f:
        lines = f.read().split("\n")
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start = i
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        if j == len(lines):
            raise SystemExit(f"{doc}:{start + 1}: a block opened here is never closed")
        previous = lines[start - 1] if start > 0 else ""
        d = DIRECTIVE.match(previous)
        directives = parse_directives(d.group(1)) if d else {}
        blocks.append(Block(doc, start + 1, m.group(1), "\n".join(lines[start + 1:j]) + "\n",
                            directives))
        i = j + 1
    return blocks


def runnable(block):
    return block.lang in ("sh", "console", "python") or "file" in block.directives


def split_script(text):
    """Commands of an sh block: continuation lines and here-documents joined."""
    commands, current, heredoc_end = [], [], None
    for line in text.rstrip("\n").split("\n"):
        current.append(line)
        if heredoc_end is not None:
            if line.strip() == heredoc_end:
                heredoc_end = None
                commands.append("\n".join(current))
                current = []
            continue
        m = re.search(r"<<-?\s*'?\"?(\w+)", line)
        if m:
            heredoc_end = m.group(1)
            continue
        if line.endswith("\\"):
            continue
        joined = "\n".join(current).strip()
        if joined and not joined.startswith("#"):
            commands.append("\n".join(current))
        current = []
    if current and "\n".join(current).strip():
        commands.append("\n".join(current))
    return commands


def split_transcript(block):
    """(command, expected output lines, expected status) per "$ " line."""
    steps = []
    for line in block.text.rstrip("\n").split("\n"):
        if line.startswith("$ "):
            steps.append([line[2:], [], 0])
        elif not steps:
            raise ValueError(f"{block.where()}: a console block must start with a \"$ \" line")
        elif re.fullmatch(r"\[\d+\]", line):
            steps[-1][2] = int(line[1:-1])
        else:
            steps[-1][1].append(line)
    return steps


def masked(line):
    return DATE_TIME.sub("<time>", line)


def wildcard(text):
    return ".*".join(re.escape(part) for part in text.split("..."))


def line_matches(expected, actual, tolerance):
    expected, actual = masked(expected), masked(actual)
    if tolerance is None:
        return re.fullmatch(wildcard(expected), actual) is not None
    # The text around the numbers must match; each number within tolerance.
    pattern = "(" + NUMBER.pattern + ")"
    m = re.fullmatch(pattern.join(wildcard(p) for p in NUMBER.split(expected)), actual)
    if m is None:
        return False
    for want, got in zip(NUMBER.findall(expected), m.groups()):
        decimals = len(want.split(".")[1]) if "." in want else 0
        if abs(float(want) - float(got)) > max(tolerance * abs(float(want)), 10.0**-decimals):
            return False
    return True


def output_matches(expected, actual, tolerance):
    """expected: lines with "..." wildcards; a line "..." matches any lines."""
    if not expected:
        return not actual
    if expected[0] == "...":
        rest = expected[1:]
        return any(output_matches(rest, actual[k:], tolerance) for k in range(len(actual) + 1))
    if not actual:
        return False
    return line_matches(expected[0], actual[0], tolerance) and output_matches(
        expected[1:], actual[1:], tolerance)


class Runner:
    def __init__(self, source, build):
        self.source, self.build = source, build
        self.failures = []

    def environment(self, socket=None):
        env = dict(os.environ)
        env["PATH"] = os.path.join(self.build, "services") + os.pathsep + env.get("PATH", "")
        env["LC_ALL"] = "C.UTF-8"
        env["COLUMNS"] = "100"
        env["PYTHONPATH"] = os.path.join(self.source, "services", "clients", "python")
        env.pop("OMEGAD_SOCKET", None)
        if socket:
            env["OMEGAD_SOCKET"] = socket
        return env

    def scratch(self, doc):
        work = tempfile.mkdtemp(prefix="omega-doc-" + os.path.basename(doc) + "-")
        for name in TOP_LEVEL:
            target = self.build if name == "build" else os.path.join(self.source, name)
            if os.path.exists(target):
                os.symlink(target, os.path.join(work, name))
        return work

    def run_command(self, command, work, env, stop_after):
        process = subprocess.Popen(["bash", "-o", "pipefail", "-c", command], cwd=work, env=env,
                                   stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, start_new_session=True)
        limit = float(stop_after) if stop_after else COMMAND_TIMEOUT_S
        try:
            out, _ = process.communicate(timeout=limit)
            stopped = False
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGINT)
            try:
                out, _ = process.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                out, _ = process.communicate()
                return 137, out.decode(errors="replace"), "did not stop 10 s after SIGINT"
            stopped = True
        text = out.decode(errors="replace")
        if stopped and not stop_after:
            return process.returncode, text, f"still running after {COMMAND_TIMEOUT_S} s"
        return process.returncode, text, None

    def start_daemon(self, work, env):
        socket = os.path.join(work, "omegad-sim.sock")
        log = open(os.path.join(work, "omegad.log"), "wb")
        args = [os.path.join(self.build, "services", "omegad"), "--config",
                os.path.join(self.source, "config", "sim.toml")]
        if os.geteuid() == 0:
            args.append("--allow-root")
        daemon = subprocess.Popen(args, cwd=work, env=env, stdin=subprocess.DEVNULL, stdout=log,
                                  stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            probe = subprocess.run([os.path.join(self.build, "services", "omegactl"), "--socket",
                                    socket, "get"], env=env, capture_output=True)
            if probe.returncode == 0:
                return daemon, socket
            if daemon.poll() is not None:
                break
            time.sleep(0.2)
        daemon.kill()
        daemon.wait()
        with open(os.path.join(work, "omegad.log"), encoding="utf-8", errors="replace") as f:
            raise RuntimeError("the simulated omegad did not answer within 20 s:\n" + f.read())

    def fail(self, block, message):
        self.failures.append(f"{block.where()}: {message}")
        print(f"FAIL {block.where()}: {message}", flush=True)

    def run_block(self, block, work):
        if "file" in block.directives:
            name = block.option("file")
            with open(os.path.join(work, name), "w", encoding="utf-8") as f:
                f.write(block.text)
            print(f"file {block.where()}: {name}", flush=True)
            return
        env = self.environment()
        daemon = None
        if "daemon" in block.directives:
            daemon, socket = self.start_daemon(work, env)
            env = self.environment(socket)
        try:
            if block.lang == "console":
                self.run_transcript(block, work, env)
            elif block.lang == "python":
                self.run_python(block, work, env)
            else:
                self.run_script(block, work, env)
        finally:
            if daemon:
                daemon.send_signal(signal.SIGTERM)
                daemon.wait(timeout=20)

    def run_script(self, block, work, env):
        silent = "silent" in block.directives
        for command in split_script(block.text):
            status, out, problem = self.run_command(command, work, env, block.option("stop-after"))
            if problem:
                self.fail(block, f"{command!r}: {problem}\n{out}")
                return
            if silent and out:
                self.fail(block, f"{command!r} must print nothing; it printed:\n{out}")
                return
            if not silent and status not in self.good_statuses(block):
                self.fail(block, f"{command!r} exited with status {status}:\n{out}")
                return
        print(f"ok   {block.where()}", flush=True)

    def run_python(self, block, work, env):
        script = os.path.join(work, f"block-{block.line}.py")
        with open(script, "w", encoding="utf-8") as f:
            f.write(block.text)
        status, out, problem = self.run_command(f"python3 {script}", work, env,
                                                block.option("stop-after"))
        if problem or status not in self.good_statuses(block):
            self.fail(block, f"the Python block {problem or f'exited with status {status}'}:\n{out}")
            return
        print(f"ok   {block.where()}", flush=True)

    @staticmethod
    def good_statuses(block):
        # A command stopped by Ctrl-C may end as the shell reports it.
        return (0, 130, -signal.SIGINT) if block.option("stop-after") else (0,)

    def run_transcript(self, block, work, env):
        tolerance = block.option("numbers")
        tolerance = float(tolerance) if tolerance else None
        for command, expected, want_status in split_transcript(block):
            status, out, problem = self.run_command(command, work, env, block.option("stop-after"))
            if problem:
                self.fail(block, f"{command!r}: {problem}\n{out}")
                return
            actual = out.rstrip("\n").split("\n") if out.strip() else []
            if status != want_status:
                self.fail(block, f"{command!r} exited with status {status}, the page shows "
                          f"{want_status}:\n{out}")
                return
            if not output_matches(expected, actual, tolerance):
                self.fail(block, f"{command!r} printed what the page does not show.\n"
                          "--- the page:\n" + "\n".join(expected) +
                          "\n--- the tool:\n" + "\n".join(actual))
                return
        print(f"ok   {block.where()}", flush=True)


OPT_OUT_TABLE = "docs/testing.md"


def first_command(block):
    return block.text.split("\n", 1)[0].strip()


def table_cell(text):
    return text.replace("|", "\\|")


def listed_opt_outs(source):
    """(doc, first command) of each row of the opt-out table in docs/testing.md."""
    rows = set()
    with open(os.path.join(source, OPT_OUT_TABLE), encoding="utf-8") as f:
        for line in f:
            m = re.match(r"^\| `([^`]+\.md)` \| `(.*?)` \| ", line)
            if m:
                rows.add((m.group(1), m.group(2).replace("\\|", "|")))
    return rows


def documents(source):
    docs = ["README.md"]
    docs += sorted("docs/" + name for name in os.listdir(os.path.join(source, "docs"))
                   if name.endswith(".md"))
    return docs


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    if len(args) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    source, build = os.path.abspath(args[0]), os.path.abspath(args[1])
    docs = args[2:] or documents(source)
    blocks = [b for doc in docs for b in read_blocks(source, doc) if runnable(b)]
    skipped_blocks = [b for b in blocks if "skip" in b.directives]
    if "--list" in argv:
        # The rows of docs/testing.md's table of blocks that opt out.
        for b in skipped_blocks:
            print(f"| `{b.doc}` | `{table_cell(first_command(b))}` | {b.option('skip')} |")
        return 0
    runner = Runner(source, build)
    if not args[2:]:
        listed = listed_opt_outs(source)
        actual = {(b.doc, first_command(b)) for b in skipped_blocks}
        for doc, command in sorted(actual - listed):
            runner.failures.append(f"{doc}: the block `{command}` opts out but "
                                   f"{OPT_OUT_TABLE} does not list it (--list prints the rows)")
        for doc, command in sorted(listed - actual):
            runner.failures.append(f"{OPT_OUT_TABLE} lists `{command}` in {doc}, which is not "
                                   "a block that opts out (--list prints the rows)")
        for failure in runner.failures:
            print("FAIL " + failure, flush=True)
    ran = skipped = 0
    for doc in docs:
        work = runner.scratch(doc)
        try:
            for block in (b for b in blocks if b.doc == doc):
                if "skip" in block.directives:
                    skipped += 1
                    print(f"skip {block.where()}: {block.option('skip')}", flush=True)
                    continue
                ran += 1
                try:
                    runner.run_block(block, work)
                except (RuntimeError, ValueError) as error:
                    runner.fail(block, str(error))
        finally:
            shutil.rmtree(work, ignore_errors=True)
    print(f"{ran} blocks run, {skipped} skipped (each names its reason), "
          f"{len(runner.failures)} failed")
    return 1 if runner.failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
