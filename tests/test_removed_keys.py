"""Keys an older version had: a file that still gives one is told what to do instead."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError

from pathfinder.ciberrato.config import ClientConfig
from pathfinder.cli import main


def test_an_old_config_file_names_each_removed_key_and_its_new_home(tmp_path: Path, capsys):
    old = tmp_path / "old.toml"
    old.write_text("[localiser]\nmax_beam_deg = 12.0\n[ir]\ncone_half_angle_deg = 6.0\n")
    assert main(["run", "--config", str(old)]) == 2
    err = capsys.readouterr().err
    assert "max_beam_deg was removed: set survey.max_beam_deg" in err
    assert "cone_half_angle_deg was removed" in err and "beam_half_angle_deg" in err


def test_the_client_no_longer_takes_ir_angles_the_profile_owns_them():
    with pytest.raises(ValidationError, match=r"ir_angles was removed: .*robot\.ir_sensors"):
        ClientConfig.model_validate({"ir_angles": [0.0, 90.0]})
    assert "ir_angles" not in ClientConfig.model_fields
