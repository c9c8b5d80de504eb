#!/usr/bin/python3
"""The repository stands alone: every reference in it points at a file it has.

Usage: check_references.py SOURCE_DIR
       check_references.py --self-test   (the rules against a planted tree)

Scans the files of the repository (``git ls-files`` of SOURCE_DIR, tracked and untracked but
not ignored; without git, a walk of the tree) and fails, listing every finding as
``FILE:LINE: RULE: TEXT``, on

  outside-path    an absolute path of a build machine (under work, home, root, Users,
                  mnt, srv, scratch), a fixed file name under /tmp/, or a relative path
                  that climbs out of the repository (../shared, ../../x from the top);
  foreign-doc     a mention of documents the repository does not have (the old design notes
                  named MODEL, DESIGN and STYLE, the "design" pack) or of issue numbers
                  ("issue 4", "item 7");
  missing-file    a reference to a repository file that does not exist: a Markdown link
                  target, a path dir/file.ext whose first folder is a top-level folder of the
                  repository (in backticks, in comments, anywhere), or "see X.md".

The first two rules also scan binary files (an HDF5 test file stores its inputs as text);
the third scans text files only. Run by ctest as Docs.ReferencesStayInsideTheRepository.
"""
import os
import re
import subprocess
import sys
from pathlib import Path

# Files the rules do not apply to, each with the reason.
EXCLUDED = {
    # This checker spells out the patterns it looks for.
    "tests/docs/check_references.py",
}

OUTSIDE_PATH = [
    re.compile(r"(?<![\w.~$-])/(?:work|home|root|Users|mnt|srv|scratch)/"),
    re.compile(r"(?<![\w.~$-])/tmp/[\w.-]"),
    re.compile(r"\.\./shared\b"),
    re.compile(r"(?<![\w.-])shared/(?:docs|reference|data)\b"),
]
FOREIGN_DOC = [
    re.compile(r"\b(?:MODEL|DESIGN|STYLE)\.md\b"),
    re.compile(r"\bdesign[ -]pack\b", re.IGNORECASE),
    re.compile(r"\bissues? #?\d", re.IGNORECASE),
    re.compile(r"\bitems? \d+\b"),
]
# A relative path that starts with ../ (resolved against the file's folder).
PARENT_PATH = re.compile(r"(?<![\w./$}-])((?:\.\./)+[\w.-][\w./-]*)")
# dir/.../file.ext: at least one folder, an extension of a file kind the repository holds.
FILE_PATH = re.compile(
    r"(?<![\w./$}:-])((?:[\w-][\w.-]*/)+[\w.-]*\.(?:md|cpp|hpp|h|py|sh|json|csv|txt|cmake|in"
    r"|h5|png|expected))(?![\w/])")
MARKDOWN_LINK = re.compile(r"\]\(([^)\s]+)\)")
SEE_MD = re.compile(r"\b[Ss]ee (?:also )?`?([\w./-]+\.md)\b")
# Placeholders in usage examples (tests/data/bad_configs/NAME.json), not file names.
PLACEHOLDERS = {"NAME", "FILE", "OUT", "DIR", "DATA", "SETUP", "RESULTS", "SUMMARY", "SHARD"}


def repository_files(root):
    try:
        listed = subprocess.run(
            ["git", "-C", str(root), "ls-files", "-z", "--cached", "--others",
             "--exclude-standard"],
            check=True, capture_output=True).stdout.decode("utf-8").split("\0")
        return sorted({name for name in listed if name and (root / name).is_file()})
    except (OSError, subprocess.CalledProcessError):
        pass
    skip = {".git", "out", "__pycache__"}
    names = []
    for folder, subfolders, files in os.walk(root):
        subfolders[:] = [d for d in subfolders if d not in skip and not d.startswith("build")]
        for name in files:
            names.append((Path(folder) / name).relative_to(root).as_posix())
    return sorted(names)


def is_binary(data):
    return b"\0" in data[:8192]


def inside(root, path):
    try:
        path.resolve().relative_to(root)
        return True
    except ValueError:
        return False


def check_file(root, name, top_level, findings):
    data = (root / name).read_bytes()
    binary = is_binary(data)
    text = data.decode("latin-1") if binary else data.decode("utf-8", errors="replace")
    folder = (root / name).parent

    def add(line_no, rule, what):
        findings.append((name, line_no, rule, what))

    def exists(reference):
        return (root / reference).exists() or (folder / reference).exists()

    for line_no, line in enumerate(text.splitlines(), start=1):
        for pattern in OUTSIDE_PATH:
            for match in pattern.finditer(line):
                add(line_no, "outside-path", line.strip()[:160])
        for match in PARENT_PATH.finditer(line):
            if not inside(root, folder / match.group(1)):
                add(line_no, "outside-path", match.group(1))
        for pattern in FOREIGN_DOC:
            for match in pattern.finditer(line):
                add(line_no, "foreign-doc", line.strip()[:160])
        if binary:
            continue
        for match in FILE_PATH.finditer(line):
            reference = match.group(1)
            parts = reference.split("/")
            if any(Path(part).stem in PLACEHOLDERS for part in parts):
                continue
            if parts[0] in top_level and not exists(reference):
                add(line_no, "missing-file", reference)
        if name.endswith(".md"):
            for match in MARKDOWN_LINK.finditer(line):
                target = match.group(1).split("#")[0]
                if not target or re.match(r"^[a-z][a-z0-9+.-]*:", target):
                    continue  # an anchor on the same page, or a URL
                if not (folder / target).exists():
                    add(line_no, "missing-file", target)
        for match in SEE_MD.finditer(line):
            if not exists(match.group(1)):
                add(line_no, "missing-file", match.group(1))


def check_tree(root, excluded):
    """The files of the tree at root and their findings."""
    files = repository_files(root)
    top_level = {name.split("/")[0] for name in files if "/" in name}
    findings = []
    for name in files:
        if name not in excluded:
            check_file(root, name, top_level, findings)
    return files, findings


def self_test():
    """The rules find what they must, and nothing in a clean tree (a planted tree, no git)."""
    import shutil
    import tempfile
    root = Path(tempfile.mkdtemp(prefix="check_references_")).resolve()
    try:
        (root / "engine").mkdir()
        (root / "docs").mkdir()
        (root / "engine" / "real.hpp").write_text("// see docs/good.md\n")
        (root / "docs" / "good.md").write_text(
            "See `engine/real.hpp`, [it](../engine/real.hpp), [web](https://example.org/a.md),\n"
            "[here](#top), `tests/data/NAME.json`, `raw-data/other_repo.mat`, /dev/null.\n")
        (root / "docs" / "bad.md").write_text(
            "a /" "work/shared/x.txt b\nc .." "/shared/docs d\ne ../../../outside.txt f\n"
            "g MOD" "EL.md §3 h\ni the design" " pack j\nk issue 4 item 7 l\n"
            "m `engine/missing.hpp` n\no [x](missing.md) p\nq see absent.md r\n")
        (root / "docs" / "blob.h5").write_bytes(b"\0\1HDF\0 /home/someone/file.json \0")
        _, failures = check_tree(root, set())
        found = sorted((name, line, rule) for name, line, rule, _ in failures)
        expected = sorted([
            ("docs/bad.md", 1, "outside-path"),
            ("docs/bad.md", 2, "outside-path"), ("docs/bad.md", 2, "outside-path"),
            ("docs/bad.md", 3, "outside-path"),
            ("docs/bad.md", 4, "foreign-doc"), ("docs/bad.md", 5, "foreign-doc"),
            ("docs/bad.md", 6, "foreign-doc"), ("docs/bad.md", 6, "foreign-doc"),
            ("docs/bad.md", 7, "missing-file"), ("docs/bad.md", 8, "missing-file"),
            ("docs/bad.md", 9, "missing-file"), ("docs/blob.h5", 1, "outside-path")])
        ok = found == expected
        if not ok:
            print("self-test failed:\n  found    ", found, "\n  expected ", expected)
        return 0 if ok else 1
    finally:
        shutil.rmtree(root)


def main():
    if len(sys.argv) == 2 and sys.argv[1] == "--self-test":
        return self_test()
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    root = Path(sys.argv[1]).resolve()
    files, failures = check_tree(root, EXCLUDED)
    if not files:
        print(f"no files found under {root}", file=sys.stderr)
        return 2
    for name, line_no, rule, what in failures:
        print(f"{name}:{line_no}: {rule}: {what}")
    print(f"{len(files)} files checked, {len(failures)} findings")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
