"""README's Python example runs as written, and CI runs README's test command."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README, flags=re.DOTALL)


def test_readme_has_a_python_example():
    assert len(python_blocks()) == 1


def test_readme_python_example_runs(capsys):
    namespace: dict = {}
    exec(compile(python_blocks()[0], "README.md", "exec"), namespace)
    assert namespace["sol"].success and namespace["indirect"].success
    assert abs(namespace["indirect"].final_time / namespace["sol"].final_time - 1) < 1e-8
    assert "collocation" in capsys.readouterr().out


def test_ci_runs_the_readme_test_command():
    commands = re.findall(r"```bash\n# tests:.*?\n(.*?)\n```", README, flags=re.DOTALL)
    assert len(commands) == 1
    assert commands[0].strip() in (ROOT / ".ci" / "run").read_text()
