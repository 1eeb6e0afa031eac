#!/usr/bin/env python3
"""The shape rules of Raven's C++ sources, checked without a compiler.

    code_shape.py functions SOURCE_ROOT [--max-lines 120]
    code_shape.py members   SOURCE_ROOT [--max-members 25]
    code_shape.py self-test

`functions`: no function body (from the first line of its signature to its
closing brace, lambdas inside it included) is longer than --max-lines; the
tracked Python files outside tests/ are measured too (by their syntax tree).
`members`: no class or struct declares more than --max-members non-static
data members (a declaration `double a, b;` counts two); --except NAME=N
names a class still allowed N (more is an error, and so is an exception no
longer needed). `self-test`: the
parser on made-up sources whose function lengths and member counts are
known.

Both read every tracked .h/.cpp file outside tests/ (git ls-files) and print
one line per offender, `path:line: name: N lines` (or members), then exit 1;
with none they print a summary and exit 0. The parse is lexical: comments,
string and character literals (raw strings included) and preprocessor lines
are blanked, then braces are matched. A brace opened at namespace or class
scope after `)`, a qualifier (const, noexcept, override, final, mutable) or a
constructor's initializer list is a function body; after class/struct/union
it is a class body; after namespace or extern "C" a namespace.
"""
import argparse
import re
import subprocess
import sys

QUALIFIERS = {"const", "noexcept", "override", "final", "mutable", "volatile", "&", "&&"}
SKIP_MEMBER = re.compile(r"^\s*(using|typedef|friend|static|template|enum|class|struct|union|public|private|protected)\b")


def blank(text):
    """Comments, literals and preprocessor lines replaced by spaces (newlines kept)."""
    out = []
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c in " \t":
            out.append(c)
            i += 1
            continue
        if line_start and c == "#":  # a preprocessor line, with its continuations
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        line_start = False
        if c == "\n":
            out.append(c)
            line_start = True
            i += 1
        elif text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "R" and i + 1 < n and text[i + 1] == '"' and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            k = text.find("(", i + 2)
            delim = ")" + text[i + 2:k] + '"'
            j = text.find(delim, k)
            j = n if j < 0 else j + len(delim)
            out.append('""' + re.sub(r"[^\n]", " ", text[i + 2:j]))
            i = j
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():  # digit separator 1'000
                out.append(" ")
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (j - i - 1) + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def last_token(header):
    m = re.search(r"(&&|&|\)|\}|[A-Za-z_][A-Za-z0-9_]*)\s*$", header)
    return m.group(1) if m else ""


def kind_of(header):
    """What a brace opened at namespace or class scope after `header` opens."""
    h = " ".join(header.split())
    if re.match(r"^(inline\s+)?namespace\b", h) or h.startswith('extern ""'):
        return "namespace"
    if re.match(r"^(typedef\s+)?enum\b", h):
        return "other"
    if re.search(r"\b(class|struct|union)\b[^()=]*$", h) and "(" not in h.split(":")[0]:
        return "class"
    tok = last_token(h)
    top = re.sub(r"\([^()]*\)", "()", h)
    while re.search(r"\([^()]*\)", top.replace("()", "")):
        top = re.sub(r"\([^()]*\)", "", top)
    lam = "[" in h and "](" in h.replace(" ", "")
    if "=" in top.split("(")[0] and "operator" not in h and not lam:
        return "other"  # an initializer
    if tok == ")" or tok in QUALIFIERS or lam:
        return "function"
    if tok == "}" and re.search(r"\)\s*:", h):  # a constructor's initializer list ended by a brace init
        return "function"
    if re.search(r"\)\s*(const\s*)?->", h):
        return "function"
    return "other"


def name_of(header):
    h = " ".join(header.split())
    h = re.split(r"\)\s*:(?!:)", h)[0]
    m = re.search(r"([A-Za-z_~][A-Za-z0-9_:~<>]*(?:operator\s*\S+?)?)\s*\(", h)
    return m.group(1) if m else h[:60]


def count_declarators(stmt):
    """How many data members a class-scope declaration declares (0: not one)."""
    s = " ".join(stmt.split())
    if not s or SKIP_MEMBER.match(s) or "operator" in s:
        return 0
    if re.match(r"^(public|private|protected)\s*:", s):
        return 0
    head = s
    for sep in ("=", "{"):
        head = head.split(sep)[0]
    depth_angle = depth_paren = 0
    commas = 0
    for ch in head:
        if ch == "<":
            depth_angle += 1
        elif ch == ">":
            depth_angle -= 1
        elif ch == "(":
            if depth_angle == 0:
                return 0  # a function (or a function pointer): not a data member
            depth_paren += 1
        elif ch == ")":
            depth_paren -= 1
        elif ch == "," and depth_angle == 0 and depth_paren == 0:
            commas += 1
    return commas + 1


def scan(path, text):
    """(functions, classes): [(name, first line, lines)], [(name, line, members)]."""
    src = blank(text)
    functions, classes = [], []
    # Each open scope: [kind, name, first line, members, statement start index]
    stack = [["namespace", "", 1, 0]]
    header_start = 0  # index where the current statement/header began
    line = 1
    for i, c in enumerate(src):
        if c == "\n":
            line += 1
            continue
        top = stack[-1][0]
        if c == "{":
            if top in ("namespace", "class"):
                header = src[header_start:i]
                kind = kind_of(header)
                first = line - header.lstrip().count("\n")
                name = name_of(header) if kind == "function" else " ".join(header.split())[:60]
                stack.append([kind, name, first, 0, header_start])
                if kind != "other":
                    header_start = i + 1
            else:
                stack.append(["block", "", line, 0, i])
        elif c == "}":
            kind, name, first, members, start = stack.pop()
            if kind == "function":
                functions.append((name, first, line - first + 1))
            elif kind == "class":
                classes.append((name, first, members))
            # After a body the next statement starts; after a class body what
            # follows up to ';' names objects of it (`struct {...} a, b;`).
            # After an initializer the statement goes on to its ';'.
            if kind != "other" and stack[-1][0] in ("namespace", "class"):
                header_start = i + 1
        elif c == ";":
            if top == "class":
                stack[-1][3] += count_declarators(src[header_start:i])
            if top in ("namespace", "class"):
                header_start = i + 1
        elif c == ":" and top == "class":
            stmt = src[header_start:i].strip()
            if stmt in ("public", "private", "protected"):
                header_start = i + 1
    return functions, classes


def python_functions(text):
    """[(name, first line, lines)] of every Python function, nested ones included."""
    import ast
    return [(n.name, n.lineno, n.end_lineno - n.lineno + 1) for n in ast.walk(ast.parse(text))
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def python_sources(root):
    files = subprocess.run(["git", "-C", root, "ls-files", "*.py"], check=True,
                           capture_output=True, text=True).stdout.split()
    return sorted({f for f in files if not f.startswith("tests/")})


def sources(root):
    files = subprocess.run(["git", "-C", root, "ls-files", "*.h", "*.cpp"], check=True,
                           capture_output=True, text=True).stdout.split()
    return sorted({f for f in files if not f.startswith("tests/")})


def self_test():
    """The parser on made-up sources whose answers are known."""
    body = "\n".join("  x += %d;" % i for i in range(130))
    members = "\n".join("  double m%d = %d;  // { a brace in a comment" % (i, i) for i in range(24))
    text = r"""#include <map>
#define LONG_MACRO(a) \
  { a; }
namespace raven {
namespace {
const char* kText = "a } brace in a string";
int Long(int x) {
BODY
  auto f = [&](int y) { return y + '}'; };
  return x + f(1);
}
}  // namespace
struct Config {
MEMBERS
  double a, b;
  std::map<int, int> table{{1, 2}};
  static constexpr int kStatic = 3;
  std::function<void(int)> callback;
  int Method(int y) const { return y; }
  enum class Kind { kA, kB };
  struct Inner { int i; };
  Config() : m0(1.0), table{} { m1 = 2.0; }
};
const char* raw = R"x(int Fake() { )x";
}  // namespace raven
""".replace("BODY", body).replace("MEMBERS", members)
    functions, classes = scan("self_test.cpp", text)
    got_f = {name: n for name, _, n in functions}
    got_c = {name: n for name, _, n in classes}
    want_f = {"Long": 134, "Method": 1, "Config": 1}
    want_c = {"struct Config": 28, "struct Inner": 1}
    print(f"functions {got_f} (want {want_f})")
    print(f"classes {got_c} (want {want_c})")
    return 0 if got_f == want_f and got_c == want_c else 1


def main():
    if sys.argv[1:2] == ["self-test"]:
        return self_test()
    ap = argparse.ArgumentParser()
    ap.add_argument("rule", choices=["functions", "members"])
    ap.add_argument("root")
    ap.add_argument("--max-lines", type=int, default=120)
    ap.add_argument("--max-members", type=int, default=25)
    ap.add_argument("--list", action="store_true", help="print every function or class, longest first")
    ap.add_argument("--except", dest="exceptions", action="append", default=[], metavar="NAME=N",
                    help="a class still allowed N members (its own bound; stale once it is within --max-members)")
    a = ap.parse_args()
    allowed = {}
    for e in a.exceptions:
        name, _, n = e.partition("=")
        allowed[name] = int(n)
    used = set()
    bad, seen = [], []
    for f in sources(a.root):
        with open(f"{a.root}/{f}", encoding="utf-8") as fh:
            functions, classes = scan(f, fh.read())
        if a.rule == "functions":
            for name, first, n in functions:
                seen.append((n, f"{f}:{first}: {name}: {n} lines"))
                if n > a.max_lines:
                    bad.append(seen[-1][1])
        else:
            for name, first, n in classes:
                seen.append((n, f"{f}:{first}: {name}: {n} data members"))
                short = name.split()[-1] if name else name
                if short in allowed:
                    used.add(short)
                    if n > allowed[short]:
                        bad.append(f"{seen[-1][1]} (allowed {allowed[short]} as an exception)")
                    elif n <= a.max_members:
                        bad.append(f"{seen[-1][1]}: within the bound now; drop its --except")
                elif n > a.max_members:
                    bad.append(seen[-1][1])
    if a.rule == "functions":
        for f in python_sources(a.root):
            with open(f"{a.root}/{f}", encoding="utf-8") as fh:
                for name, first, n in python_functions(fh.read()):
                    seen.append((n, f"{f}:{first}: {name}: {n} lines"))
                    if n > a.max_lines:
                        bad.append(seen[-1][1])
    if a.list:
        for _, s in sorted(seen, reverse=True):
            print(s)
        return 0
    for name in sorted(set(allowed) - used):
        bad.append(f"--except {name}: no such class")
    bound = a.max_lines if a.rule == "functions" else a.max_members
    for s in bad:
        print(s)
    if bad:
        print(f"{len(bad)} over the bound of {bound}", file=sys.stderr)
        return 1
    what = "functions" if a.rule == "functions" else "classes"
    excepted = f" but the {len(allowed)} named exceptions" if allowed else ""
    print(f"{len(seen)} {what}, the largest {max(seen)[1] if seen else '-'}; none over {bound}{excepted}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
