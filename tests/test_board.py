"""Board layouts as data: the shipped ones, files, bad files, fixtures and the station's remembered choice."""

import json

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD, board_names, board_to_dict, load_board
from armlab.errors import BadFileError
from armlab.station.station import choose_board


def test_the_lab_board_is_the_default_and_loads_by_name():
    assert "rob550" in board_names()
    board = load_board("rob550")
    assert board == DEFAULT_BOARD and board.tag_family == "tagStandard41h12"
    assert [(t.id, t.x, t.y, t.size_mm) for t in board.tags] == [
        (1, -250.0, -25.0, 25.0), (2, 250.0, -25.0, 25.0), (3, 250.0, 275.0, 25.0), (4, -250.0, 275.0, 25.0)]
    assert board.grid_pitch == 50.0 and board.extent_x == (-500.0, 500.0) and board.extent_y == (-175.0, 475.0)
    assert [f.name for f in board.fixtures] == ["left rail", "right rail"]


def test_a_layout_file_round_trips_and_fixtures_cover_their_box(tmp_path):
    path = tmp_path / "board.json"
    path.write_text(json.dumps(board_to_dict(DEFAULT_BOARD)))
    assert load_board(path) == DEFAULT_BOARD
    rail = DEFAULT_BOARD.fixtures[1]
    x, y, z = np.array([470.0, 470.0, 300.0]), np.array([100.0, 100.0, 100.0]), np.array([20.0, 60.0, 20.0])
    covered = rail.covers(x, y, z)
    assert covered.tolist() == [True, False, False]


@pytest.mark.parametrize("text, message", [
    ("{not json", "not a valid layout"), ("[]", "JSON object"), ("[" * 5000 + "]" * 5000, "not a valid layout"),
    (json.dumps({"format": "armlab-board", "version": 2, "tags": []}), "at least 3 tags"),
    (json.dumps({"format": "armlab-board", "version": 2, "grid_pitch": -5, "tags": [
        {"id": i, "x": i, "y": 0} for i in range(3)]}), "grid_pitch"),
])
def test_a_bad_layout_is_reported_by_name_and_left_untouched(tmp_path, text, message):
    path = tmp_path / "board.json"
    path.write_text(text)
    with pytest.raises(BadFileError, match=message) as error:
        load_board(path)
    assert str(path) in str(error.value) and path.read_text() == text


def test_the_station_remembers_its_board_and_survives_a_bad_file(tmp_path):
    custom = tmp_path / "mine.json"
    doc = board_to_dict(DEFAULT_BOARD) | {"name": "mine", "extent_y": [-200.0, 500.0]}
    custom.write_text(json.dumps(doc))
    board, note = choose_board(tmp_path / "data", str(custom))
    assert board.name == "mine" and "remembered" in note
    again, note = choose_board(tmp_path / "data")
    assert again == board and "remembered" in note
    (tmp_path / "data" / "board.json").write_text("{broken")
    fallback, note = choose_board(tmp_path / "data")
    assert fallback == DEFAULT_BOARD and "not a valid layout" in note
    with pytest.raises(BadFileError):
        choose_board(tmp_path / "data", str(tmp_path / "missing.json"))
