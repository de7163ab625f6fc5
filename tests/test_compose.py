"""The container recipe: docker does not run here, so check what it would run."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent


def test_compose_names_the_service_port_and_command() -> None:
    compose = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    service = compose["services"]["pathfinder"]
    assert service["build"] == "."
    # published on this machine only; the file says how to open it to the network
    assert service["ports"] == ["127.0.0.1:8000:8000"]
    command = service["command"]
    assert command[:2] == ["pathfinder", "serve"]
    flags = dict(zip(command[2::2], command[3::2], strict=False))
    assert flags["--host"] == "0.0.0.0" and flags["--port"] == "8000"
    # 0.0.0.0 needs a token: the container makes one into its data volume.
    assert "--make-token" in command and command[command.index("--token-file") + 1].startswith(
        "/data/"
    )
    assert "--serial" not in command  # simulation by default
    assert any(v.endswith(":/data") for v in service["volumes"])


def test_compose_shows_the_serial_mapping_commented() -> None:
    text = (ROOT / "docker-compose.yml").read_text()
    assert re.search(r"^\s*#\s*devices:", text, re.M)
    assert re.search(r"^\s*#\s*-\s*/dev/ttyUSB0:/dev/ttyUSB0", text, re.M)


def test_dockerfile_serves_the_same_command_on_8000() -> None:
    text = (ROOT / "Dockerfile").read_text()
    assert "EXPOSE 8000" in text
    cmd = re.search(r"^CMD \[(.*?)\]", text, re.M | re.S)
    assert cmd is not None
    words = re.findall(r'"([^"]*)"', cmd.group(1))
    assert words[:2] == ["pathfinder", "serve"] and "--make-token" in words
    assert "COPY static" in text  # the dashboard ships in the image


def test_compose_says_how_to_open_the_port_to_the_network() -> None:
    text = (ROOT / "docker-compose.yml").read_text()
    assert re.search(r'^\s*#\s*-\s*"8000:8000"', text, re.M)
    docs = (ROOT / "docs" / "dashboard.md").read_text()
    assert "127.0.0.1 only" in docs and '`"8000:8000"`' in docs


def test_dockerfile_installs_only_the_package() -> None:
    text = (ROOT / "Dockerfile").read_text()
    install = re.search(r"^RUN (.*?)pip install (.*?)\\$", text, re.M)
    assert install is not None and install.group(2).split() == ["."]  # websockets: a dependency
    assert "websockets" in (ROOT / "pyproject.toml").read_text()


def test_dockerignore_keeps_the_build_context_to_what_the_image_copies() -> None:
    ignored = {
        line.strip()
        for line in (ROOT / ".dockerignore").read_text().splitlines()
        if line.strip() and not line.startswith("#")
    }
    for heavy in (".git", ".venv", "runs", "test-artifacts", "**/__pycache__"):
        assert heavy in ignored
    copied = re.findall(r"^COPY (.+?) \S+$", (ROOT / "Dockerfile").read_text(), re.M)
    needed = {word for line in copied for word in line.split()}
    assert needed == {"pyproject.toml", "README.md", "hatch_build.py", "pathfinder", "static"}
    assert not needed & ignored
