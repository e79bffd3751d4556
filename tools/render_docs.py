#!/usr/bin/env python3
"""Regenerate the tables of README.md and docs/*.md from the result files under docs/results/.

A document marks each generated table with two HTML comments (invisible when rendered):

    <!-- table: KIND RESULT_FILE -->
    ...the table, replaced on every run...
    <!-- end table -->

KIND is one of fusionpy.doc_tables.TABLES (its docstring says which result file each reads);
RESULT_FILE is relative to the repository root, or several separated by commas (the table then
gets {file name without .json: its content}). To update a figure, rerun the command that writes
its result file (each document says which), then this script.

    render_docs.py [FILE.md ...]     rewrite the tables in place (default: README.md and docs/*.md)
    render_docs.py --check [FILE...] change nothing; exit 1 naming every table that differs from its file
Standard library only.
"""
import argparse
import glob
import json
import os
import re

from fusionpy import doc_tables, errors

TOOL = "render_docs.py"
BLOCK = re.compile(r"(<!-- table: (\S+) (\S+) -->\n)(.*?)(<!-- end table -->)", re.S)


def render(text: str, doc: str, root: str) -> str:
    """`text` with every marked table regenerated; a bad marker or result file stops the tool,
    naming the document, the marker and what is wrong."""
    def one(m: re.Match) -> str:
        kind, path = m.group(2), m.group(3)
        where = f"{doc}: table '{kind} {path}'"
        if kind not in doc_tables.TABLES:
            errors.fail(TOOL, f"{where}: expected a kind among {', '.join(doc_tables.TABLES)}, found '{kind}'")
        paths = path.split(",")
        loaded = {}
        for p in paths:
            try:
                with open(os.path.join(root, p)) as fh:
                    loaded[os.path.splitext(os.path.basename(p))[0]] = json.load(fh)
            except OSError as e:
                errors.fail(TOOL, f"{where}: cannot read {p} ({e.strerror})")
            except json.JSONDecodeError as e:
                errors.fail(TOOL, f"{where}: {p}: expected JSON, found a parse error at line {e.lineno}: {e.msg}")
        data = loaded.popitem()[1] if len(paths) == 1 else loaded
        try:
            table = doc_tables.TABLES[kind](data)
        except (doc_tables.TableError, KeyError, TypeError, ValueError) as e:
            errors.fail(TOOL, f"{where}: {path}: {e}")
        return f"{m.group(1)}{table}\n{m.group(5)}"
    opened = text.count("<!-- table:")
    if opened != len(BLOCK.findall(text)):
        errors.fail(TOOL, f"{doc}: expected every '<!-- table: KIND FILE -->' line to be followed by '<!-- end table -->', "
                          f"found {opened} markers and {len(BLOCK.findall(text))} complete blocks")
    return BLOCK.sub(one, text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", help="markdown documents (default: README.md and docs/*.md)")
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if a table differs from its result file")
    ap.add_argument("--root", default=os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")),
                    help="the folder result-file paths are relative to (default: the repository root)")
    a = ap.parse_args()
    files = a.files or [os.path.join(a.root, "README.md")] + sorted(glob.glob(os.path.join(a.root, "docs", "*.md")))
    stale = []
    for doc in files:
        try:
            with open(doc) as fh:
                text = fh.read()
        except OSError as e:
            errors.fail(TOOL, f"{doc}: cannot read ({e.strerror})")
        new = render(text, doc, a.root)
        if new == text:
            continue
        if a.check:
            stale.append(doc)
        else:
            with open(doc, "w") as fh:
                fh.write(new)
            print(f"{doc}: tables regenerated")
    if stale:
        errors.fail(TOOL, "tables differ from their result files in " + ", ".join(stale) + " (run tools/render_docs.py)")


if __name__ == "__main__":
    main()
