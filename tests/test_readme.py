"""Every Python example of the README runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "the README has Python examples"
    monkeypatch.chdir(tmp_path)  # the examples write files
    for code in blocks:
        exec(compile(code, str(README), "exec"), {})
