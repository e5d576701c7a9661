#!/usr/bin/env python3
"""Checks that each module library of granmix calls only into itself and the modules below it
(docs/design.md's direction). For every library, the granmix symbols it leaves undefined must
be defined in one of the libraries it may use; a call the other way is reported with the
symbol and the module that defines it. Static archives resolve such a call silently when
the other module happens to be linked too, so this check does it explicitly.

usage: check_layers.py NAME=ARCHIVE[:DEP,DEP...] ...   (run by ctest as `module_layering`)
"""
import subprocess
import sys


def symbols(archive, defined):
    args = ["nm", "-C", "--defined-only" if defined else "-u", archive]
    out = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    syms = set()
    for line in out.splitlines():
        parts = line.split(maxsplit=2) if defined else line.split(maxsplit=1)
        if defined and len(parts) == 3 and parts[1] in "TWVDBR":
            syms.add(parts[2])
        elif not defined and len(parts) == 2 and parts[0] == "U":
            syms.add(parts[1])
    return {s for s in syms if s.startswith("granmix::")}


def main():
    mods = {}
    for arg in sys.argv[1:]:
        name, rest = arg.split("=", 1)
        path, _, deps = rest.partition(":")
        mods[name] = (path, [d for d in deps.split(",") if d])
    defined = {n: symbols(p, True) for n, (p, _) in mods.items()}
    bad = 0
    for name, (path, deps) in mods.items():
        allowed = set(defined[name])
        for d in deps:
            allowed |= defined.get(d, set())
        for sym in sorted(symbols(path, False) - allowed):
            owner = [n for n in mods if sym in defined[n]]
            if owner:
                print(f"{name} uses {sym} from {owner[0]}, which it may not (allowed: {', '.join(deps) or 'none'})")
                bad += 1
    print(f"{len(mods)} modules, {bad} call(s) against the layering")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
