"""Replace one `## Heading` section of results/bench.md, keeping the others.

Each benchmark runner (scripts/bench_promp.sh, scripts/bench_dynamics.sh) owns one section of
the shared report; this is the one place that splices a section in. The section runs from its
heading to the next `## ` heading or the end of the file. Written to a temporary file and
renamed, so a failed run leaves the old report intact.

Library use: `replace_section(out_path, new_section_text)`; command line:
`python3 scripts/bench_section.py --section FILE --out results/bench.md`.
"""
import argparse
import os
import re
import tempfile


def replace_section(out_path, new_section):
    heading = new_section.splitlines()[0]
    if not heading.startswith("## "):
        raise SystemExit("bench_section: a section must start with a '## ' heading, got %r" % heading)
    old = ""
    if os.path.exists(out_path):
        with open(out_path) as f:
            old = f.read()
    if not old.strip():
        old = "# Benchmarks\n\n"
    pattern = re.compile(r"^" + re.escape(heading) + r"\n.*?(?=^## |\Z)", re.S | re.M)
    body = new_section.rstrip("\n") + "\n\n"
    if pattern.search(old):
        text = pattern.sub(lambda _: body, old, count=1)
    else:
        text = old.rstrip("\n") + "\n\n" + body
    text = text.rstrip("\n") + "\n"
    directory = os.path.dirname(os.path.abspath(out_path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".bench.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, out_path)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--section", required=True, help="file holding the new section")
    ap.add_argument("--out", default="results/bench.md")
    args = ap.parse_args()
    with open(args.section) as f:
        replace_section(args.out, f.read())
