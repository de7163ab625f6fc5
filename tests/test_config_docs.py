import re
from pathlib import Path

from pathfinder.commands.config import to_toml
from pathfinder.runtime.config_file import load_run_config
from pathfinder.runtime.run_config import RunConfig


def test_documented_defaults_are_the_real_defaults():
    text = (Path(__file__).parent.parent / "docs" / "configuration.md").read_text()
    block = re.search(r"<!-- defaults -->\n```toml\n(.*?)```", text, re.S)
    assert block, "docs/configuration.md lost its defaults block"
    assert block.group(1) == to_toml(RunConfig()), (
        "regenerate docs/configuration.md (pathfinder config)"
    )


def test_printed_defaults_load_back_unchanged(tmp_path):
    path = tmp_path / "agent.toml"
    path.write_text(to_toml(RunConfig()))
    assert load_run_config(path) == RunConfig()
