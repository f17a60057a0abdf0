#!/usr/bin/env python3
"""Lines of code per module and the longest functions per module, as Markdown tables.

Usage:
    tools/code_metrics.py [ROOT] [--top N] [--json FILE]

ROOT is a clutterpick checkout (default: the one this script is in). The modules are
include/clutterpick/<m>/ with src/<m>/ (C++ .h/.cc), apps/clutterpick/ as `app` and
python/src/ as `python`; tests/ and bench/ are listed apart, outside the library's total.

Printed (Markdown, to stdout):
  - per module: files, raw lines, code lines (neither blank nor only comment), functions,
    functions over 80 lines;
  - per module: its N longest functions (default 5) with file:line, their span in lines (from
    the first line of the signature to the closing brace, both counted), their code lines and
    the lambdas they hold.

Functions are found by a scan of the token stream (comments, strings, character literals and
preprocessor lines skipped; braces matched): a brace at namespace or class scope whose
statement holds a parameter list opens a function body, and everything to its matching brace
(lambdas and local classes too) belongs to that function. Member functions defined in a class
body are named Class::name. No compiler is needed, so the same script measures any revision.
Function spans agree with clang's AST (clang++ -Xclang -ast-dump=json) on the project's
files, but for two conventions: a `template <...>` head line is not counted, and `= default`
definitions are no functions here.

--json FILE also writes every function found; --compare FILE, such a file of another
revision, adds a table of both side by side.

Example, before and after a change:
    tools/code_metrics.py /path/to/old-checkout --json before.json > before.md
    tools/code_metrics.py . --compare before.json > after.md
"""

import argparse
import json
import os
import re
import sys

SOURCE_EXTENSIONS = (".h", ".hpp", ".cc", ".cpp")
LONG_FUNCTION_LINES = 80  # the readability limit the reasoning modules aim for

CONTROL_KEYWORDS = {"if", "for", "while", "switch", "catch", "return", "sizeof", "alignof",
                    "decltype", "static_assert", "noexcept", "requires", "alignas"}
# Words whose parenthesis before a function's name is not its parameter list.
SKIPPED_PARENS = {"__attribute__", "__declspec", "alignas", "decltype", "requires", "noexcept"}
SCOPE_KEYWORDS = {"namespace", "class", "struct", "union", "enum"}
IDENT = re.compile(r"[A-Za-z_]\w*")


class Token:
    __slots__ = ("text", "line")

    def __init__(self, text, line):
        self.text = text
        self.line = line


def tokenize(source):
    """Tokens of C++ source with their 1-based lines, and the set of lines that hold code."""
    tokens = []
    code_lines = set()
    i = 0
    n = len(source)
    line = 1
    at_line_start = True  # only whitespace since the last newline
    while i < n:
        c = source[i]
        if c == "\n":
            line += 1
            i += 1
            at_line_start = True
            continue
        if c in " \t\r\f\v":
            i += 1
            continue
        if c == "\\" and i + 1 < n and source[i + 1] == "\n":  # line continuation
            i += 2
            line += 1
            continue
        if source.startswith("//", i):
            while i < n and source[i] != "\n":
                i += 1
            continue
        if source.startswith("/*", i):
            end = source.find("*/", i + 2)
            end = n if end < 0 else end + 2
            line += source.count("\n", i, end)
            i = end
            continue
        if c == "#" and at_line_start:
            # A preprocessor directive, to its unescaped end of line: code, but no tokens.
            start_line = line
            while i < n and source[i] != "\n":
                if source[i] == "\\" and i + 1 < n and source[i + 1] == "\n":
                    line += 1
                    i += 2
                    continue
                if source.startswith("/*", i):
                    end = source.find("*/", i + 2)
                    end = n if end < 0 else end + 2
                    line += source.count("\n", i, end)
                    i = end
                    continue
                if source.startswith("//", i):
                    while i < n and source[i] != "\n":
                        i += 1
                    break
                i += 1
            code_lines.update(range(start_line, line + 1))
            continue
        at_line_start = False
        start_line = line
        # Raw string literal: R"delim( ... )delim", with an optional encoding prefix.
        m = re.compile(r'(?:u8|u|U|L)?R"([^()\\ ]{0,16})\(').match(source, i)
        if m:
            close = ")" + m.group(1) + '"'
            end = source.find(close, m.end())
            end = n if end < 0 else end + len(close)
            line += source.count("\n", i, end)
            code_lines.update(range(start_line, line + 1))
            tokens.append(Token('""', start_line))
            i = end
            continue
        if c == '"' or c == "'":
            j = i + 1
            while j < n and source[j] != c:
                if source[j] == "\\":
                    j += 1
                elif source[j] == "\n":
                    break  # unterminated: stop at the line's end
                j += 1
            code_lines.add(line)
            tokens.append(Token('""' if c == '"' else "''", line))
            i = j + 1
            continue
        if c.isalpha() or c == "_":
            m = IDENT.match(source, i)
            word = m.group(0)
            # An encoding prefix glued to a string or character literal is part of it.
            if word in ("u8", "u", "U", "L") and m.end() < n and source[m.end()] in "\"'":
                i = m.end()
                continue
            tokens.append(Token(word, line))
            code_lines.add(line)
            i = m.end()
            continue
        if c.isdigit() or (c == "." and i + 1 < n and source[i + 1].isdigit()):
            # A number, digit separators and exponents included.
            j = i + 1
            while j < n and (source[j].isalnum() or source[j] in "._'" or
                             (source[j] in "+-" and source[j - 1] in "eEpP")):
                j += 1
            tokens.append(Token(source[i:j], line))
            code_lines.add(line)
            i = j
            continue
        if source.startswith("::", i):
            tokens.append(Token("::", line))
            i += 2
        elif source.startswith("->", i):
            tokens.append(Token("->", line))
            i += 2
        else:
            tokens.append(Token(c, line))
            i += 1
        code_lines.add(line)
    return tokens, code_lines


def match_forward(tokens, i, open_text, close_text):
    """Index of the token closing the bracket that opens at tokens[i]."""
    depth = 0
    for j in range(i, len(tokens)):
        t = tokens[j].text
        if t == open_text:
            depth += 1
        elif t == close_text:
            depth -= 1
            if depth == 0:
                return j
    return len(tokens) - 1


def strip_template_prefix(stmt):
    """The statement without leading `template <...>` heads and [[attributes]]."""
    k = 0
    while k < len(stmt):
        t = stmt[k].text
        if t == "template" and k + 1 < len(stmt) and stmt[k + 1].text == "<":
            depth = 0
            k += 1
            while k < len(stmt):
                if stmt[k].text == "<":
                    depth += 1
                elif stmt[k].text == ">":
                    depth -= 1
                    if depth == 0:
                        break
                elif stmt[k].text in ("(", "{"):  # `template <int N = f(1)>`: skip the bracket
                    k = match_forward(stmt, k, stmt[k].text, ")" if stmt[k].text == "(" else "}")
                k += 1
            k += 1
        elif t == "[" and k + 1 < len(stmt) and stmt[k + 1].text == "[":
            k = match_forward(stmt, k, "[", "]") + 1
        else:
            break
    return stmt[k:]


def top_level_paren(stmt):
    """Index of the `(` that opens stmt's parameter list: the first outside <...> (so not the
    one of `std::array<T, sizeof(U)>`), after an `operator`'s symbol; None where an `=` comes
    first (a variable and its initialiser)."""
    angle = 0
    k = 0
    while k < len(stmt):
        t = stmt[k].text
        if t == "operator":
            # operator(), operator<, operator<<=, operator new[]: the list is the next `(`
            # after the symbol.
            k += 2 if k + 1 < len(stmt) and stmt[k + 1].text == "(" else 1
            while k < len(stmt) and stmt[k].text != "(":
                k += 1
            return k if k < len(stmt) else None
        if t in SKIPPED_PARENS and k + 1 < len(stmt) and stmt[k + 1].text == "(":
            k = match_forward(stmt, k + 1, "(", ")") + 1  # __attribute__((...)), decltype(...)
            continue
        if t == "<":
            angle += 1
        elif t == ">" and angle > 0:
            angle -= 1
        elif t == "(" and angle == 0:
            return k
        elif t == "(":
            k = match_forward(stmt, k, "(", ")")
        elif t == "=" and angle == 0:
            return None
        k += 1
    return None


def skip_angles_back(stmt, k):
    """Index of the token before the `<` that matches the `>` at stmt[k]."""
    depth = 0
    while k >= 0:
        if stmt[k].text == ">":
            depth += 1
        elif stmt[k].text == "<":
            depth -= 1
            if depth == 0:
                break
        k -= 1
    return k - 1


def function_name(stmt, paren):
    """The (possibly qualified) name before the parameter list that opens at stmt[paren], or
    None where none is (a cast, an expression)."""
    k = paren - 1
    name = None
    # An operator: `operator()`, `operator==`, `operator<<`, `operator new[]`.
    for j in range(max(0, paren - 4), paren):
        if stmt[j].text == "operator":
            symbol = "".join(t.text for t in stmt[j + 1:paren])
            name = "operator" + (" " + symbol if IDENT.match(symbol) else symbol)
            k = j - 1
            break
    if name is None:
        if k >= 0 and stmt[k].text == ">":  # a specialisation's arguments: Foo<int>(...)
            k = skip_angles_back(stmt, k)
        if k < 0 or not IDENT.fullmatch(stmt[k].text):
            return None
        name = stmt[k].text
        k -= 1
        if k >= 0 and stmt[k].text == "~":
            name = "~" + name
            k -= 1
    if re.fullmatch(r"[A-Z][A-Z0-9_]*", name) and k < 0:
        # A macro that opens a body, TEST(Suite, Name) or PYBIND11_MODULE(name, m): its
        # arguments name it.
        close = match_forward(stmt, paren, "(", ")")
        return name + "(" + " ".join(t.text for t in stmt[paren + 1:close]).replace(" ,", ",") + ")"
    # Qualifiers: A::B::name, A<T>::name.
    while k >= 1 and stmt[k].text == "::":
        q = k - 1
        if stmt[q].text == ">":
            q = skip_angles_back(stmt, q)
        if q < 0 or not IDENT.fullmatch(stmt[q].text):
            break
        name = stmt[q].text + "::" + name
        k = q - 1
    return name


def classify(stmt):
    """What a `{` at namespace or class scope opens: ('scope', name) for a namespace, class,
    struct, union or enum; ('function', name) for a function body; ('data', None) otherwise."""
    body = strip_template_prefix(stmt)
    if not body:
        return "data", None
    first = body[0].text
    if first == "extern" and len(body) >= 2 and body[1].text == '""':
        return "scope", None  # extern "C" { ... }
    if first == "namespace" or (first == "inline" and len(body) > 1 and
                                body[1].text == "namespace"):
        return "scope", None
    # class/struct/union/enum, possibly after `typedef` or `alignas(...)`: a scope unless a
    # parameter list follows the name (`struct Foo MakeFoo() {`).
    for k, t in enumerate(body):
        if t.text in SCOPE_KEYWORDS:
            name = None
            for u in body[k + 1:]:
                if u.text in (":", "{", "final"):
                    break
                if IDENT.fullmatch(u.text) and u.text not in ("class", "struct", "alignas"):
                    name = u.text
            if not any(u.text == "(" for u in body[k + 1:]) or first == "enum":
                return "scope", name
            break
        if t.text == "(":
            break
    paren = top_level_paren(body)
    if paren is None:
        return "data", None
    name = function_name(body, paren)
    if name is None or name in CONTROL_KEYWORDS:
        return "data", None
    # A `= [..](..) {` lambda at namespace scope is found by top_level_paren returning None
    # (the `=` comes first); so a name here is a function's.
    return "function", name


def ctor_body_brace(stmt, k):
    """Whether the `{` at stmt position k (after a constructor's init list) opens the body: it
    does unless it directly follows a member's name (a braced initialiser, `b_{b}`)."""
    prev = stmt[k - 1].text if k >= 1 else ""
    return prev in (")", "}") or prev in ("noexcept", "const", "override", "final")


def has_init_list(stmt):
    """Whether stmt, a function header, continues with a constructor's `:` init list."""
    body = strip_template_prefix(stmt)
    paren = top_level_paren(body)
    if paren is None:
        return False
    close = match_forward(body, paren, "(", ")")
    return any(t.text == ":" for t in body[close + 1:])


def count_lambdas(tokens, start, end):
    """Lambdas whose introducer `[` lies within tokens[start:end]."""
    count = 0
    for k in range(start, end):
        if tokens[k].text != "[":
            continue
        prev = tokens[k - 1].text if k > 0 else ""
        if prev == "[" or (k + 1 < end and tokens[k + 1].text == "["):
            continue  # [[attribute]]
        if IDENT.fullmatch(prev) and prev not in ("return", "co_return", "co_yield", "throw"):
            continue  # a subscript: a[i]
        if prev in (")", "]", '""', "''") or (prev and prev[0].isdigit()):
            continue
        close = match_forward(tokens, k, "[", "]")
        nxt = tokens[close + 1].text if close + 1 < len(tokens) else ""
        if nxt in ("(", "{", "<", "mutable", "->", "noexcept", "constexpr"):
            count += 1
    return count


def scan_functions(path, tokens, code_lines):
    """Every function definition in one file: name, first line, last line, code lines, lambdas."""
    functions = []
    scopes = []  # names of the enclosing classes (None for namespaces and the like)
    stmt = []  # tokens of the current statement at namespace or class scope
    i = 0
    n = len(tokens)
    while i < n:
        t = tokens[i]
        if t.text in (";",):
            stmt = []
            i += 1
            continue
        if t.text == "}":
            if scopes:
                scopes.pop()
            stmt = []
            i += 1
            continue
        if t.text in (":",) and len(stmt) >= 1 and stmt[-1].text in ("public", "private",
                                                                     "protected"):
            stmt = []  # an access specifier
            i += 1
            continue
        if t.text == "(":
            # Keep parentheses whole: what is inside cannot open a scope.
            close = match_forward(tokens, i, "(", ")")
            stmt.extend(tokens[i:close + 1])
            i = close + 1
            continue
        if t.text != "{":
            stmt.append(t)
            i += 1
            continue
        # An opening brace at namespace or class scope.
        kind, name = classify(stmt)
        if kind == "function" and has_init_list(stmt):
            # In a constructor's init list, braces after a member's name are its initialiser.
            if not ctor_body_brace(stmt + [t], len(stmt)):
                close = match_forward(tokens, i, "{", "}")
                stmt.extend(tokens[i:close + 1])
                i = close + 1
                continue
        if kind == "scope":
            scopes.append(name)
            stmt = []
            i += 1
            continue
        close = match_forward(tokens, i, "{", "}")
        if kind == "function":
            body = strip_template_prefix(stmt)  # the signature, without a template head
            first_line = body[0].line if body else t.line
            last_line = tokens[close].line
            classes = [s for s in scopes if s]
            qualified = "::".join(classes + [name]) if classes and "::" not in name else name
            functions.append({
                "name": qualified,
                "file": path,
                "line": first_line,
                "end": last_line,
                "lines": last_line - first_line + 1,
                "code_lines": sum(1 for ln in range(first_line, last_line + 1)
                                  if ln in code_lines),
                "lambdas": count_lambdas(tokens, i, close),
            })
            stmt = []
        else:
            # A braced initialiser of a variable, or a namespace-scope lambda: part of the
            # statement, which a `;` ends.
            stmt.extend(tokens[i:close + 1])
        i = close + 1
    return functions


def module_files(root):
    """(module, [files]) for every module, in the project's module order where known."""
    modules = {}

    def add(module, directory):
        if not os.path.isdir(directory):
            return
        for dirpath, dirnames, filenames in os.walk(directory):
            dirnames.sort()
            for f in sorted(filenames):
                if f.endswith(SOURCE_EXTENSIONS):
                    modules.setdefault(module, []).append(os.path.join(dirpath, f))

    include = os.path.join(root, "include", "clutterpick")
    src = os.path.join(root, "src")
    names = set()
    for base in (include, src):
        if os.path.isdir(base):
            names.update(d for d in os.listdir(base) if os.path.isdir(os.path.join(base, d)))
    order = ["core", "cell", "physics", "world", "perception", "model", "pomdp", "planner",
             "agent", "eval"]
    for m in order + sorted(names - set(order)):
        if m in names:
            add(m, os.path.join(include, m))
            add(m, os.path.join(src, m))
    add("app", os.path.join(root, "apps", "clutterpick"))
    add("python", os.path.join(root, "python", "src"))
    library = list(modules)
    add("tests", os.path.join(root, "tests"))
    add("bench", os.path.join(root, "bench"))
    return modules, library


def measure(root):
    modules, library = module_files(root)
    result = []
    for module, files in modules.items():
        raw = code = 0
        functions = []
        for f in files:
            with open(f, encoding="utf-8", errors="replace") as fh:
                text = fh.read()
            tokens, code_lines = tokenize(text)
            raw += text.count("\n") + (0 if text.endswith("\n") or not text else 1)
            code += len(code_lines)
            functions += scan_functions(os.path.relpath(f, root), tokens, code_lines)
        result.append({"module": module, "library": module in library, "files": len(files),
                       "raw_lines": raw, "code_lines": code, "functions": functions})
    return result


def markdown(result, root, top):
    out = [f"# Code metrics of `{os.path.abspath(root)}`", ""]
    out += ["## Lines per module", "",
            "Code lines: neither blank nor only comment. Functions over "
            f"{LONG_FUNCTION_LINES} lines by span (signature to closing brace).", "",
            "| module | files | raw lines | code lines | functions | over "
            f"{LONG_FUNCTION_LINES} lines | longest (lines) |",
            "|---|---:|---:|---:|---:|---:|---|"]
    totals = [0, 0, 0, 0, 0]
    for m in result:
        fs = m["functions"]
        longest = max(fs, key=lambda f: f["lines"]) if fs else None
        over = sum(1 for f in fs if f["lines"] > LONG_FUNCTION_LINES)
        name = m["module"] if m["library"] else f"*{m['module']}* (not in total)"
        longest_text = f"`{longest['name']}` ({longest['lines']})" if longest else "–"
        out.append(f"| {name} | {m['files']} | {m['raw_lines']} | {m['code_lines']} | "
                   f"{len(fs)} | {over} | {longest_text} |")
        if m["library"]:
            for k, v in enumerate((m["files"], m["raw_lines"], m["code_lines"], len(fs), over)):
                totals[k] += v
        if m["library"] and not any(x["library"] for x in result[result.index(m) + 1:]):
            out.append(f"| **total** | {totals[0]} | {totals[1]} | {totals[2]} | {totals[3]} | "
                       f"{totals[4]} | |")
    out += ["", f"## The {top} longest functions per module", "",
            "Lines: the span from the signature's first line to the closing brace; code: its "
            "lines neither blank nor only comment; lambdas: lambdas it holds.", "",
            "| module | function | where | lines | code | lambdas |",
            "|---|---|---|---:|---:|---:|"]
    for m in result:
        fs = sorted(m["functions"], key=lambda f: (-f["lines"], f["file"], f["line"]))[:top]
        for k, f in enumerate(fs):
            out.append(f"| {m['module'] if k == 0 else ''} | `{f['name']}` | "
                       f"{f['file']}:{f['line']} | {f['lines']} | {f['code_lines']} | "
                       f"{f['lambdas']} |")
    return "\n".join(out) + "\n"


def comparison(before, after):
    """A Markdown table of code lines and longest functions, module by module, of two
    measurements (what --json writes)."""
    old = {m["module"]: m for m in before}
    new = {m["module"]: m for m in after}
    out = ["## Before and after", "",
           "| module | code lines before | after | change | functions over "
           f"{LONG_FUNCTION_LINES} lines before | after | longest before | longest after |",
           "|---|---:|---:|---:|---:|---:|---|---|"]

    def longest(m):
        if not m or not m["functions"]:
            return "–"
        f = max(m["functions"], key=lambda f: f["lines"])
        return f"`{f['name']}` ({f['lines']})"

    def over(m):
        return sum(1 for f in m["functions"] if f["lines"] > LONG_FUNCTION_LINES) if m else 0

    for name in list(old) + [n for n in new if n not in old]:
        a, b = old.get(name), new.get(name)
        ca, cb = (a["code_lines"] if a else 0), (b["code_lines"] if b else 0)
        out.append(f"| {name} | {ca} | {cb} | {cb - ca:+d} | {over(a)} | {over(b)} | "
                   f"{longest(a)} | {longest(b)} |")
    return "\n".join(out) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("root", nargs="?",
                        default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        help="a clutterpick checkout (default: this script's)")
    parser.add_argument("--top", type=int, default=5, help="longest functions per module")
    parser.add_argument("--json", metavar="FILE", help="also write every function found")
    parser.add_argument("--compare", metavar="FILE",
                        help="a --json file of another revision: adds a before/after table")
    args = parser.parse_args()
    if not os.path.isdir(os.path.join(args.root, "src")):
        sys.exit(f"code_metrics.py: {args.root}: no src/ here, not a clutterpick checkout")
    result = measure(args.root)
    sys.stdout.write(markdown(result, args.root, args.top))
    if args.compare:
        with open(args.compare, encoding="utf-8") as fh:
            sys.stdout.write("\n" + comparison(json.load(fh), result))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(result, fh, indent=1)


if __name__ == "__main__":
    main()
