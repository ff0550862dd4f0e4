#!/usr/bin/env python3
"""The tree's structural rules (docs/architecture.md, "Rules the tree keeps"), checked:

  1. no C++ or Python source file over 650 lines;
  2. no C++ function over 150 lines outside tests/ (a brace-matching scan with comments
     and strings removed: it counts from the line of the opening brace of a function
     body to its closing brace);
  3. no code outside the estimator registry (estimators/registry.cc) compares an
     estimator's name or makes an estimator by a literal name: `== "separated"`,
     `"eq9" !=`, `MakeEstimator("output-error"`, `.Make("joint"` (tests may; the names
     are read from the registry's table).

    check_source_rules.py SOURCE_DIR

Exit 0 when all hold, else 1 with one line per violation.
"""

import os
import re
import sys

MAX_FILE_LINES = 650
MAX_FUNCTION_LINES = 150
SOURCE_DIRS = ("core", "solvers", "estimators", "experiments", "bench", "fuzz", "python", "tests", "examples")
SOURCE_ENDINGS = (".cc", ".h", ".py")


def sources(root):
    for top in SOURCE_DIRS:
        for folder, dirs, files in os.walk(os.path.join(root, top)):
            dirs[:] = [d for d in dirs if not d.startswith("build") and d != "__pycache__"]
            for name in files:
                if name.endswith(SOURCE_ENDINGS):
                    yield os.path.relpath(os.path.join(folder, name), root)


def stripped(text):
    """C++ text with comments, raw strings, strings and character literals blanked
    (newlines kept, so line numbers hold)."""
    def blank(match):
        return re.sub(r"[^\n]", " ", match.group(0))
    text = re.sub(r'R"(\w*)\((.|\n)*?\)\1"', blank, text)
    text = re.sub(r"//[^\n]*", blank, text)
    text = re.sub(r"/\*(.|\n)*?\*/", blank, text)
    text = re.sub(r'"(\\.|[^"\\\n])*"', blank, text)
    text = re.sub(r"'(\\.|[^'\\\n])*'", blank, text)
    return text


FUNCTION_HEAD = re.compile(r"\)\s*(const|override|final|noexcept|mutable|\s)*(->\s*[\w:<>,\s*&]+)?\s*$")
CONSTRUCTOR_HEAD = re.compile(r"\)\s*:\s*[^;{}]*$")
CONTROL_HEAD = re.compile(r"\b(if|for|while|switch|catch)\s*\(.*\)\s*$", re.S)


def long_functions(path, text):
    """(line, length) of function bodies over MAX_FUNCTION_LINES lines."""
    text = stripped(text)
    stack, line, out = [], 1, []
    for i, c in enumerate(text):
        if c == "\n":
            line += 1
        elif c == "{":
            head = text[max(0, i - 400):i].rstrip()
            last = head[head.rfind(";") + 1:] if ";" in head else head
            is_function = (not any(kind == "f" for kind, _ in stack)
                           and (FUNCTION_HEAD.search(head) or CONSTRUCTOR_HEAD.search(head))
                           and not CONTROL_HEAD.search(last[-200:]))
            stack.append(("f" if is_function else "o", line))
        elif c == "}" and stack:
            kind, start = stack.pop()
            if kind == "f" and line - start + 1 > MAX_FUNCTION_LINES:
                out.append((start, line - start + 1))
    return out


def registry_names(root):
    text = open(os.path.join(root, "estimators", "registry.cc"), encoding="utf-8").read()
    table = text[text.index("ProductionEstimatorRows()"):]
    return set(re.findall(r'EstimatorRow<\w+>\(\s*"([\w-]+)"', table)) | set(re.findall(r'\{"([\w-]+)",', table))


def name_uses(text, names):
    alternatives = "|".join(re.escape(n) for n in sorted(names))
    patterns = [rf'[=!]=\s*"({alternatives})"', rf'"({alternatives})"\s*[=!]=',
                rf'MakeEstimator\(\s*"({alternatives})"', rf'\.Make\(\s*"({alternatives})"']
    for number, row in enumerate(text.split("\n"), 1):
        code = row.split("#")[0] if False else row
        if code.lstrip().startswith(("//", "#")):
            continue
        for pattern in patterns:
            if re.search(pattern, code):
                yield number, row.strip()


def main(root):
    problems = []
    names = registry_names(root)
    if not names:
        problems.append("estimators/registry.cc: no estimator names found in ProductionEstimatorRows()")
    for path in sorted(sources(root)):
        text = open(os.path.join(root, path), encoding="utf-8", errors="replace").read()
        lines = text.count("\n") + (0 if text.endswith("\n") else 1)
        if lines > MAX_FILE_LINES:
            problems.append(f"{path}: {lines} lines (at most {MAX_FILE_LINES})")
        testing = path.startswith(("tests" + os.sep, os.path.join("python", "tests")))
        if path.endswith((".cc", ".h")) and not testing:
            for start, length in long_functions(path, text):
                problems.append(f"{path}:{start}: a function of {length} lines (at most {MAX_FUNCTION_LINES})")
        if not testing and path != os.path.join("estimators", "registry.cc"):
            for number, row in name_uses(text, names):
                problems.append(f"{path}:{number}: an estimator's name compared or made outside the registry: {row}")
    for p in problems:
        print(p)
    print(f"{len(problems)} violation{'s' if len(problems) != 1 else ''} of the source rules")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "."))
