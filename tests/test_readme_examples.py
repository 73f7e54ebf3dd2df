"""The README's Python example runs as written: the first ```python block of the section
``## Scripting a run from Python`` (any heading naming Python and a run or a case), executed
in an empty folder."""

from __future__ import annotations

import importlib.util
import re
import textwrap
from pathlib import Path

import pytest

import particle_erosion as pe

README = Path(__file__).resolve().parents[1] / "README.md"

HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")

TITLE = "Scripting a run from Python"
"""The section's title in the README; else the first heading naming Python and a run or
a case."""


def _is_python_section(title: str) -> bool:
    t = title.lower()
    return "python" in t and ("run" in t or "case" in t)


def python_example(text: str) -> tuple[str | None, str | None]:
    """``(heading, code)``: the README section about scripting a run from Python and its first
    ```python block (None where the section has none); ``(None, None)`` without the section.
    The block must come before the next heading of the same or a higher level."""
    lines = text.splitlines()
    headings = [(i, m) for i, m in enumerate(map(HEADING.match, lines)) if m]
    exact = [(i, m) for i, m in headings if m.group(2) == TITLE]
    loose = [(i, m) for i, m in headings if _is_python_section(m.group(2))]
    if not (exact or loose):
        return None, None
    i, m = (exact or loose)[0]
    level, title, start = len(m.group(1)), lines[i].strip(), i + 1
    block: list[str] | None = None
    for line in lines[start:]:
        if block is None:
            m = HEADING.match(line)
            if m and len(m.group(1)) <= level:
                break
            if re.match(r"^\s*```\s*python\s*$", line):
                block = []
        elif re.match(r"^\s*```\s*$", line):
            return title, textwrap.dedent("\n".join(block))
        else:
            block.append(line)
    return title, None


SAMPLE = """\
# Tool

## Running

```python
print("not this one")
```

## Scripting a run from Python

Some text.

```bash
echo no
```

```python
# a comment, not a heading
x = 1
```

## Next
```python
y = 2
```
"""


def test_the_example_is_found_in_its_section():
    title, code = python_example(SAMPLE)
    assert title == "## Scripting a run from Python"
    assert code == "# a comment, not a heading\nx = 1"


def test_the_exact_title_wins_over_another_python_heading():
    text = ("## Run it from Python 3.11\n```python\na = 1\n```\n" + SAMPLE)
    assert python_example(text) == ("## Scripting a run from Python",
                                    "# a comment, not a heading\nx = 1")
    assert python_example(text.replace("Scripting a run from Python", "Other"))[1] == "a = 1"


def test_no_section_and_a_section_without_code():
    assert python_example("# Tool\n\n## Install\n\n```python\nx = 1\n```\n") == (None, None)
    title, code = python_example("## Scripting a run from Python\n\ntext\n\n## Next\n"
                                 "```python\nx = 1\n```\n")
    assert title is not None and code is None


def test_readme_python_example_runs(tmp_path, monkeypatch):
    title, code = python_example(README.read_text(encoding="utf-8"))
    if title is None:
        pytest.skip("README.md has no section '## Scripting a run from Python' (a heading "
                    "naming Python and a run or case) whose example this test would run")
    assert code is not None, f"README.md's section {title!r} has no ```python block"
    if "_frame(" in code and importlib.util.find_spec("pandas") is None:
        pytest.skip("the README's example makes pandas DataFrames and pandas is not installed "
                    "(pip install -e '.[test]' installs it)")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__main__"}
    exec(compile(code, f"README.md ({title})", "exec"), namespace)
    results = [v for v in namespace.values() if isinstance(v, pe.CaseResult)]
    assert results, "the README's example made no particle_erosion.run_case result"
    for r in results:
        assert r.status == "complete", r.summary
        assert r.files["hdf5"].is_file()
