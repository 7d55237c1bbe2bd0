#!/usr/bin/env python3
"""Lengths of C++ function definitions, in lines from the opening to the closing brace.

Usage: function_lengths.py [--max N] [--top K] PATH...   (files or folders: *.cpp, *.h, *.hpp)
Prints the K longest functions (default 10) as "LINES  FILE:LINE  NAME"; with --max, exits 1
when any function is longer than N lines (for CI-like checks). A brace counter, not a parser:
comments, strings and character literals are blanked first; a brace opens a function when the
text before it (back to the last ';', '{' or '}') has a parameter list and is no control
statement, namespace, class or initialiser. Lambdas and local classes count towards the
function that holds them.
"""
import argparse
import pathlib
import re
import sys

CONTROL = {"if", "for", "while", "switch", "catch", "do", "else", "try", "return"}
SCOPES = ("namespace", "class", "struct", "enum", "union", "extern")


def blank(text):
    """Comments, string and char literals replaced by spaces (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == 'R' and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = text.find(")" + m.group(1) + '"', i)
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():  # digit separator 1'000
                out.append(" ")
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(" " * (min(j + 1, n) - i))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def is_function_header(header):
    h = " ".join(header.split())
    if "(" not in h or h.endswith("=") or h.endswith(","):
        return False
    words = re.findall(r"[A-Za-z_]\w*", h)
    if not words or words[0] in CONTROL or words[0] in SCOPES:
        return False
    if re.match(r"^(template\s*<.*>\s*)?(class|struct|union)\b", h):
        return False
    if h.startswith("(") or h.startswith("["):  # a lambda or a parenthesised expression
        return False
    return True


def name_of(header):
    h = " ".join(header.split())
    m = re.search(r"([~\w:<>]+)\s*\(", h)
    return m.group(1) if m else h[:40]


def functions(path):
    text = blank(path.read_text(errors="replace"))
    results, stack, last = [], [], 0  # stack entries: (kind, line, name)
    line = 1
    for i, c in enumerate(text):
        if c == "\n":
            line += 1
        elif c in ";{}":
            if c == "{":
                inside = any(k == "function" for k, _, _ in stack)
                header = text[last:i]
                if not inside and is_function_header(header):
                    stack.append(("function", line, name_of(header)))
                else:
                    stack.append(("block", line, ""))
            elif c == "}" and stack:
                kind, start, name = stack.pop()
                if kind == "function":
                    results.append((line - start + 1, str(path), start, name))
            last = i + 1
    return results


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("paths", nargs="+")
    ap.add_argument("--max", type=int, default=0, help="exit 1 when a function is longer than this")
    ap.add_argument("--top", type=int, default=10, help="how many of the longest to print")
    a = ap.parse_args()
    files = []
    for p in map(pathlib.Path, a.paths):
        files += sorted(q for q in p.rglob("*") if q.suffix in (".cpp", ".h", ".hpp")) if p.is_dir() else [p]
    all_fns = sorted((f for p in files for f in functions(p)), reverse=True)
    for n, path, start, name in all_fns[: a.top]:
        print(f"{n:5d}  {path}:{start}  {name}")
    over = [f for f in all_fns if a.max and f[0] > a.max]
    if over:
        print(f"{len(over)} function(s) longer than {a.max} lines", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
