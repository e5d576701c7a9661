#!/usr/bin/python3
"""docs/format.md documents every column granmix writes, and the docs name no path outside the
repository.

    /usr/bin/python3 tests/scripts/check_format_doc.py REPO GRANMIX_EXE

1. Runs `granmix run` on a tiny mixture (126 particles, two states, every optional part on:
   both bulk-modulus methods, the beta -> 1 limit, the certificate when built in) in a temporary
   directory, reads the header of its states.csv and pv.csv, and checks that each column is
   named in docs/format.md: in the first cell of a row of that file's column table, written
   `col` (a row may name several, `K_AA`, `K_AB`; a `prefix_*` entry covers its prefix).
2. Checks that README.md and docs/*.md name no path outside the repository: no `../shared`
   (or any `../` that climbs out of the repository from the file's folder) and no absolute
   path of a machine (/work/, /home/, /root/; a scratch /tmp/ in an example command is fine).
3. Checks that no text file of the repository (docs, sources, scripts, configurations) holds a
   merge-conflict marker line (`<<<<<<< `, `=======`, `>>>>>>> `) left by a merge.
Exit status 1 with every problem listed."""
import csv
import glob
import os
import re
import subprocess
import sys
import tempfile

CONFIG = "[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.72, 0.80]\n"


def documented(doc, marker):
    """Column names of the table that follows the HTML comment starting with `marker`."""
    at = doc.find("<!-- " + marker)
    if at < 0:
        return None
    names, started = set(), False
    for line in doc[at:].splitlines()[1:]:
        if line.startswith("|"):
            started = True
            first = line.split("|")[1]
            names.update(re.findall(r"`([^`]+)`", first))
        elif started:
            break
    return names


def covered(col, names):
    if col in names:
        return True
    return any(n.endswith("*") and col.startswith(n[:-1]) for n in names)


def header(path):
    with open(path, newline="") as f:
        return next(csv.reader(f))


def outside_paths(repo):
    problems = []
    files = [os.path.join(repo, "README.md")] + sorted(glob.glob(os.path.join(repo, "docs", "*.md")))
    absolute = re.compile(r"(?<![\w.~-])/(work|home|root)/")
    for path in files:
        rel = os.path.relpath(path, repo)
        folder = os.path.dirname(path)
        for n, line in enumerate(open(path, encoding="utf-8"), 1):
            if "../shared" in line:
                problems.append(f"{rel}:{n}: names ../shared: {line.strip()}")
                continue
            for m in re.finditer(r"(?:\.\./)+[\w./-]*", line):
                target = os.path.normpath(os.path.join(folder, m.group(0)))
                if os.path.relpath(target, repo).startswith(".."):
                    problems.append(f"{rel}:{n}: path outside the repository: {m.group(0)}")
            m = absolute.search(line)
            if m:
                problems.append(f"{rel}:{n}: absolute path of this machine: {line.strip()}")
    return problems


TEXT_SUFFIXES = (".md", ".cpp", ".hpp", ".h", ".py", ".toml", ".txt", ".cmake", ".sh", ".ipynb", ".in", ".json", ".csv")


def conflict_markers(repo):
    problems = []
    marker = re.compile(r"^(<{7} |={7}$|>{7} )")
    for root, dirs, files in os.walk(repo):
        dirs[:] = [d for d in dirs if d not in (".git", "build") and not d.startswith("build-")]
        for name in files:
            if not name.endswith(TEXT_SUFFIXES) and name not in ("setup", "run", "main", "test"):
                continue
            path = os.path.join(root, name)
            try:
                lines = open(path, encoding="utf-8").read().splitlines()
            except (UnicodeDecodeError, OSError):
                continue
            for n, line in enumerate(lines, 1):
                if marker.match(line):
                    problems.append(f"{os.path.relpath(path, repo)}:{n}: merge-conflict marker: {line[:40]}")
    return problems


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    repo, exe = sys.argv[1], sys.argv[2]
    doc = open(os.path.join(repo, "docs", "format.md"), encoding="utf-8").read()
    problems = []
    with tempfile.TemporaryDirectory(prefix="granmix_format_doc_") as tmp:
        cfg = os.path.join(tmp, "c.toml")
        with open(cfg, "w") as f:
            f.write(CONFIG)
        out = os.path.join(tmp, "run")
        res = subprocess.run([exe, "run", cfg, "--out", out, "--quiet"], capture_output=True, text=True)
        if res.returncode != 0:
            sys.exit(f"granmix run failed ({res.returncode}):\n{res.stderr}")
        for table, marker in (("states.csv", "states.csv columns"), ("pv.csv", "pv.csv columns")):
            names = documented(doc, marker)
            if names is None:
                problems.append(f"docs/format.md: no table after '<!-- {marker}'")
                continue
            cols = header(os.path.join(out, table))
            if len(cols) < (100 if table == "states.csv" else 8):
                problems.append(f"{table}: only {len(cols)} columns in the header: not a real run's table")
            for c in cols:
                if not covered(c, names):
                    problems.append(f"{table}: column {c} is not documented in docs/format.md")
    problems += outside_paths(repo)
    problems += conflict_markers(repo)
    for p in problems:
        print(p)
    print(f"{len(problems)} problem(s)")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
