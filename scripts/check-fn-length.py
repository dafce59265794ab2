#!/usr/bin/env python3
"""Fails (exit 1) when a Rust function is longer than the limit (default 150 lines).

Usage: scripts/check-fn-length.py [--max N] [--top K] [PATH ...]   (default PATH: src)

A function's length is counted from its `fn` line to its closing brace, both included, so it
is what a reader scrolls through (doc comments and attributes above it are not counted). The
scanner matches braces with a small Rust lexer (line and nested block comments, string, byte
and raw string literals, char literals vs lifetimes), so braces inside strings or comments and
rustfmt's multi-line signatures do not confuse it. Functions nested in functions (and the
methods of impls) are measured on their own. `--top K` also prints the K longest.
"""
import argparse
import pathlib
import re
import sys

FN_RE = re.compile(r"\bfn\s+([A-Za-z_][A-Za-z0-9_]*)")


def mask(src):
    """`src` with comments and the contents of string/char literals replaced by spaces
    (newlines kept), so only code braces and keywords remain."""
    out = list(src)
    i, n = 0, len(src)

    def blank(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = src[i]
        nxt = src[i + 1] if i + 1 < n else ""
        if c == "/" and nxt == "/":
            j = src.find("\n", i)
            j = n if j < 0 else j
            blank(i, j)
            i = j
        elif c == "/" and nxt == "*":
            depth, j = 1, i + 2
            while j < n and depth:
                if src.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif src.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            blank(i, j)
            i = j
        elif c in "rb" and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_")):
            m = re.match(r'(br|r)(#*)"', src[i:])
            if m:
                end = '"' + m.group(2)
                j = src.find(end, i + m.end())
                j = n if j < 0 else j + len(end)
                blank(i + m.end(), j - len(end))
                i = j
            elif c == "b" and nxt in "\"'":
                i += 1  # the literal itself is handled next round
            else:
                i += 1
        elif c == '"':
            j = i + 1
            while j < n and src[j] != '"':
                j += 2 if src[j] == "\\" else 1
            blank(i + 1, j)
            i = j + 1
        elif c == "'":
            # char literal ('x', '\n', '\u{1F600}') or a lifetime ('a)
            m = re.match(r"'(\\(u\{[0-9A-Fa-f]+\}|x[0-9A-Fa-f]{2}|.)|[^\\'])'", src[i:])
            if m:
                blank(i + 1, i + m.end() - 1)
                i += m.end()
            else:
                i += 1
        else:
            i += 1
    return "".join(out)


def functions(path):
    """(name, first line, line count) of every function with a body in `path`."""
    src = pathlib.Path(path).read_text(encoding="utf-8")
    code = mask(src)
    line_of = lambda pos: code.count("\n", 0, pos) + 1
    for m in FN_RE.finditer(code):
        # the body starts at the first `{` after the signature; a `;` first means no body
        j = m.end()
        depth_paren = 0
        while j < len(code):
            ch = code[j]
            if ch in "([<":
                depth_paren += 1
            elif ch in ")]" or (ch == ">" and code[j - 1] != "-"):
                depth_paren -= 1
            elif ch == ";" and depth_paren <= 0:
                j = -1
                break
            elif ch == "{" and depth_paren <= 0:
                break
            j += 1
        if j < 0 or j >= len(code):
            continue
        depth, k = 0, j
        while k < len(code):
            if code[k] == "{":
                depth += 1
            elif code[k] == "}":
                depth -= 1
                if depth == 0:
                    break
            k += 1
        start, end = line_of(m.start()), line_of(k)
        yield m.group(1), start, end - start + 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max", type=int, default=150)
    ap.add_argument("--top", type=int, default=0)
    ap.add_argument("paths", nargs="*", default=["src"])
    a = ap.parse_args()
    found = []
    for p in a.paths:
        root = pathlib.Path(p)
        files = [root] if root.is_file() else sorted(root.rglob("*.rs"))
        for f in files:
            for name, line, count in functions(f):
                found.append((count, f"{f}:{line}", name))
    if not found:
        print(f"check-fn-length: no functions found under {a.paths}", file=sys.stderr)
        return 1
    found.sort(reverse=True)
    for count, where, name in found[: a.top]:
        print(f"{count:5} lines  {where}  {name}")
    over = [f for f in found if f[0] > a.max]
    for count, where, name in over:
        print(f"check-fn-length: {where}: fn {name} is {count} lines (limit {a.max})", file=sys.stderr)
    if over:
        print(f"check-fn-length: {len(over)} function(s) over {a.max} lines; split them", file=sys.stderr)
        return 1
    print(f"check-fn-length: {len(found)} functions, longest {found[0][0]} lines ({found[0][2]}, {found[0][1]}), limit {a.max}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
