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
    assert "8000:8000" in service["ports"]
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
