"""Colour tables, board layouts and truth.json are checked value by value: numbers are numbers (not strings or
booleans), whole where they must be, finite and in range; flags are booleans. A bad file raises BadFileError
naming it and is left untouched; an oversized one is refused from its size."""

import json
import subprocess

import pytest

from armlab.board import DEFAULT_BOARD, board_to_dict, load_board
from armlab.errors import BadFileError
from armlab.vision.colors import colors_to_dict, default_colors, load_colors
from armlab.vision.truth import TRUTH_FILE, Piece, Truth, load_truth, truth_to_dict


def colour_case(change):
    def make():
        doc = colors_to_dict(default_colors())
        change(doc)
        return doc
    return make


def board_case(change):
    def make():
        doc = board_to_dict(DEFAULT_BOARD)
        change(doc)
        return doc
    return make


def truth_case(change):
    def make():
        doc = truth_to_dict(Truth((Piece(523.2, 187.7, "cube", "red", "large"),), labeller_notes="by hand"))
        change(doc)
        return doc
    return make


def first_range(doc):
    return doc["colors"]["red"]["HSV"][0]


def first_tag(doc):
    return doc["tags"][0]


def first_piece(doc):
    return doc["pieces"][0]


COLOUR_CASES = {
    "bound as a string": (colour_case(lambda d: first_range(d)[0].__setitem__(0, "0")), "must be a whole number"),
    "bound as a boolean": (colour_case(lambda d: first_range(d)[1].__setitem__(1, True)), "must be a whole number"),
    "bound as a fraction": (colour_case(lambda d: first_range(d)[1].__setitem__(2, 254.5)), "must be a whole number"),
    "bound negative": (colour_case(lambda d: first_range(d)[0].__setitem__(1, -1)), "lower[1] is -1"),
    "range of two values": (colour_case(lambda d: first_range(d).__setitem__(0, [0, 0])), "must hold 3 items"),
    "ranges as an object": (colour_case(lambda d: d["colors"]["red"].update(HSV={"lo": 0})), "red HSV must be a list"),
    "bgr as text": (colour_case(lambda d: d["colors"]["red"].update(bgr="red")), "'bgr' must be a list"),
    "bgr over 255": (colour_case(lambda d: d["colors"]["red"].update(bgr=[0, 0, 256])), "'bgr'[2] is 256"),
    "space as a list": (colour_case(lambda d: d.update(space=["HSV"])), "'space' must be one of"),
    "colour as a list": (colour_case(lambda d: d["colors"].update(red=[1])), "red must be a JSON object"),
}
BOARD_CASES = {
    "tag x as a string": (board_case(lambda d: first_tag(d).update(x="-250")), "tag 1 'x' must be a finite number"),
    "tag id as a boolean": (board_case(lambda d: first_tag(d).update(id=True)), "tag 1 'id' must be a whole number"),
    "tag id as a fraction": (board_case(lambda d: first_tag(d).update(id=1.5)), "tag 1 'id' must be a whole number"),
    "tag far away": (board_case(lambda d: first_tag(d).update(y=1e12)), "tag 1 'y' is 1e+12"),
    "tag size zero": (board_case(lambda d: first_tag(d).update(size_mm=0)), "'size_mm' is 0"),
    "tag not an object": (board_case(lambda d: d["tags"].__setitem__(0, [1, 2])), "tag 1 must be a JSON object"),
    "grid too fine": (board_case(lambda d: d.update(grid_pitch=1e-9)), "'grid_pitch' is 1e-09"),
    "grid span as text": (board_case(lambda d: d.update(grid_x="wide")), "'grid_x' must be a list"),
    "grid span reversed": (board_case(lambda d: d.update(grid_y=[475.0, -175.0])), "low < high"),
    "fixture height as text": (board_case(lambda d: d["fixtures"][0].update(top_mm="35")), "'top_mm' must be a"),
    "unknown tag family": (board_case(lambda d: d.update(tag_family="tag99h1")), "'tag_family' must be one of"),
    "name as a number": (board_case(lambda d: d.update(name=7)), "'name' must be a string"),
}
TRUTH_CASES = {
    "u as a string": (truth_case(lambda d: first_piece(d).update(u="523")), "piece 0: u must be a finite number"),
    "v negative": (truth_case(lambda d: first_piece(d).update(v=-5.0)), "piece 0: v is -5"),
    "v beyond any image": (truth_case(lambda d: first_piece(d).update(v=1e9)), "piece 0: v is 1e+09"),
    "on_board as text": (truth_case(lambda d: first_piece(d).update(on_board="no")), "on_board must be true or false"),
    "touching as a number": (truth_case(lambda d: first_piece(d).update(touching=0)), "touching must be true or false"),
    "stack level a boolean": (truth_case(lambda d: first_piece(d).update(stack_level=True)), "stack_level must be a"),
    "stack level a fraction": (truth_case(lambda d: first_piece(d).update(stack_level=1.5)), "stack_level must be a"),
    "size as a number": (truth_case(lambda d: first_piece(d).update(size=38)), "size must be one of"),
    "note as a number": (truth_case(lambda d: first_piece(d).update(note=3)), "note must be a string"),
    "calibration_ok as text": (truth_case(lambda d: d.update(calibration_ok="yes")), "'calibration_ok' must be true"),
    "excluded not text": (truth_case(lambda d: d.update(excluded=[{"arm": 1}])), "'excluded'[0] must be a string"),
    "pieces as an object": (truth_case(lambda d: d.update(pieces={"u": 1})), "'pieces' must be a list"),
}


def write(path, doc):
    text = json.dumps(doc)
    path.write_text(text)
    return text


def refused(load, path, text, says):
    with pytest.raises(BadFileError) as error:
        load()
    message = str(error.value)
    assert str(path) in message and says in message and "\n" not in message
    assert path.read_text() == text


@pytest.mark.parametrize("case", COLOUR_CASES, ids=list(COLOUR_CASES))
def test_a_colour_table_with_a_bad_value_is_refused(tmp_path, case):
    make, says = COLOUR_CASES[case]
    path = tmp_path / "colors.json"
    refused(lambda: load_colors(path), path, write(path, make()), says)


@pytest.mark.parametrize("case", BOARD_CASES, ids=list(BOARD_CASES))
def test_a_board_layout_with_a_bad_value_is_refused(tmp_path, case):
    make, says = BOARD_CASES[case]
    path = tmp_path / "board.json"
    refused(lambda: load_board(path), path, write(path, make()), says)


@pytest.mark.parametrize("case", TRUTH_CASES, ids=list(TRUTH_CASES))
def test_a_truth_file_with_a_bad_value_is_refused(tmp_path, case):
    make, says = TRUTH_CASES[case]
    path = tmp_path / TRUTH_FILE
    refused(lambda: load_truth(tmp_path), path, write(path, make()), says)


def test_the_documents_the_cases_start_from_load(tmp_path):
    write(tmp_path / "colors.json", colour_case(lambda d: None)())
    write(tmp_path / "board.json", board_case(lambda d: None)())
    write(tmp_path / TRUTH_FILE, truth_case(lambda d: None)())
    assert load_colors(tmp_path / "colors.json") == default_colors()
    assert load_board(tmp_path / "board.json") == DEFAULT_BOARD
    assert load_truth(tmp_path).pieces == (Piece(523.2, 187.7, "cube", "red", "large"),)


@pytest.mark.parametrize(("name", "load", "limit"), [
    ("colors.json", load_colors, "1 MB a colour table"),
    ("board.json", load_board, "1 MB a board layout"),
    (TRUTH_FILE, lambda path: load_truth(path.parent), "10 MB a truth file"),
])
def test_an_oversized_file_is_refused_saying_the_limit(tmp_path, name, load, limit):
    path = tmp_path / name
    path.write_text("{}")
    subprocess.run(["truncate", "-s", "50M", str(path)], check=True)  # sparse: no time, no disk space
    with pytest.raises(BadFileError, match=f"is 50 MB, more than the {limit}"):
        load(path)
