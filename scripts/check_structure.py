#!/usr/bin/env python3
"""Report source files and functions that have grown past the project's limits.

Limits: no file over 800 lines, no function over 100 lines, in src/ and app/.
A function is a top-level brace block (at namespace or class scope) whose
opening line carries a parameter list: lambdas and local blocks nested inside
it count towards the function that holds them. Comments, string and character
literals are blanked before braces are matched, so braces inside them do not
count.

Usage: scripts/check_structure.py [--max-file N] [--max-function N] [DIR ...]
Exits 1 when any file or function is over its limit, 0 otherwise.
"""

import argparse
import os
import re
import sys

SOURCE_ENDINGS = (".cpp", ".hpp", ".h", ".cc", ".cxx", ".hh")

# Keywords that open a brace block which is not a function body.
NOT_FUNCTION = re.compile(
    r"^\s*(namespace|struct|class|union|enum|extern)\b|"
    r"=\s*$|\b(struct|class|union|enum)\s+\w*\s*(final)?\s*(:[^(]*)?$"
)


def blank_comments_and_literals(text):
    """Return text with comments and string/char literals replaced by spaces,
    newlines kept, so line numbers and brace positions stay where they were."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        nxt = text[i + 1] if i + 1 < n else ""
        if c == "/" and nxt == "/":
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif c == "/" and nxt == "*":
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "R" and nxt == '"' and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            # Raw string literal R"delim( ... )delim".
            k = text.find("(", i + 2)
            delim = text[i + 2:k] if k >= 0 else ""
            end = text.find(")" + delim + '"', k + 1) if k >= 0 else -1
            j = n if end < 0 else end + len(delim) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"' or (c == "'" and not (i > 0 and text[i - 1].isalnum())):
            # A quote after a digit or letter is a digit separator (1'000), not a literal.
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(" " * (j - i))
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def header_before(code, pos):
    """The text between the previous statement end or block boundary and pos:
    what introduces the brace block opened at pos."""
    start = max(code.rfind(";", 0, pos), code.rfind("{", 0, pos), code.rfind("}", 0, pos))
    return code[start + 1:pos]


def is_function_header(header):
    head = " ".join(header.split())
    if not head or head.startswith("#"):
        return False
    # Drop preprocessor lines that sit between the previous block and this one.
    lines = [ln for ln in header.splitlines() if not ln.strip().startswith("#")]
    head = " ".join(" ".join(lines).split())
    if NOT_FUNCTION.search(head):
        return False
    return "(" in head and ")" in head


def long_functions(path, limit):
    """(name, first line, length) of every function in path longer than limit lines."""
    with open(path, encoding="utf-8", errors="replace") as f:
        code = blank_comments_and_literals(f.read())
    found = []
    depth = 0
    current = None  # (name, first line, depth outside its body) of the function being read
    line = 1
    for pos, c in enumerate(code):
        if c == "\n":
            line += 1
        elif c == "{":
            if current is None:
                header = header_before(code, pos)
                if is_function_header(header):
                    flat = " ".join(header.split())
                    name_match = re.search(r"([\w:~]+(?:operator\S*)?)\s*\(", flat)
                    name = name_match.group(1) if name_match else "?"
                    body = header.lstrip()
                    first_line = line - body.count("\n")
                    current = (name, first_line, depth)
            depth += 1
        elif c == "}":
            depth -= 1
            if current is not None and depth == current[2]:
                # A brace initialiser in a constructor's member list (x_{a}, y_{b} {...})
                # closes before the body opens: the function goes on.
                rest = code[pos + 1:pos + 200].lstrip()
                if rest[:1] in (",", "{"):
                    continue
                name, first_line, _ = current
                length = line - first_line + 1
                if length > limit:
                    found.append((name, first_line, length))
                current = None
    return found


def source_files(roots):
    for root in roots:
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames.sort()
            for name in sorted(filenames):
                if name.endswith(SOURCE_ENDINGS):
                    yield os.path.join(dirpath, name)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-file", type=int, default=800, help="most lines a file may have")
    parser.add_argument("--max-function", type=int, default=100, help="most lines a function may have")
    parser.add_argument("dirs", nargs="*", help="folders to read (default: src app, beside this script)")
    args = parser.parse_args()
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    roots = args.dirs or [os.path.join(repo, "src"), os.path.join(repo, "app")]

    problems = 0
    for path in source_files(roots):
        shown = os.path.relpath(path, repo) if not args.dirs else path
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = sum(1 for _ in f)
        if lines > args.max_file:
            print(f"{shown}: {lines} lines (file limit {args.max_file})")
            problems += 1
        for name, start, length in long_functions(path, args.max_function):
            print(f"{shown}:{start}: {name}: {length} lines (function limit {args.max_function})")
            problems += 1
    if problems:
        print(f"{problems} over the limits")
        return 1
    print("no file over {} lines, no function over {} lines".format(args.max_file, args.max_function))
    return 0


if __name__ == "__main__":
    sys.exit(main())
